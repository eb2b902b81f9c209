#pragma once
// Typed, move-only RAII handles for OpenGL objects (bgfx / LearnOpenGL
// lesson: GPU objects always have destructors). A handle deletes its object
// when destroyed; the owning context must be current then.
// Internal to padface_render.

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <utility>

namespace padface::synth::gl {

template <void (*Delete)(GLuint)>
class Handle {
 public:
  Handle() = default;
  explicit Handle(GLuint id) : id_(id) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, 0)) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      Reset();
      id_ = std::exchange(o.id_, 0);
    }
    return *this;
  }
  ~Handle() { Reset(); }
  GLuint get() const { return id_; }
  explicit operator bool() const { return id_ != 0; }
  void Reset() {
    if (id_ != 0) Delete(id_);
    id_ = 0;
  }

 private:
  GLuint id_ = 0;
};

inline void DeleteBuffer(GLuint id) { glDeleteBuffers(1, &id); }
inline void DeleteVertexArray(GLuint id) { glDeleteVertexArrays(1, &id); }
inline void DeleteTexture(GLuint id) { glDeleteTextures(1, &id); }
inline void DeleteFramebuffer(GLuint id) { glDeleteFramebuffers(1, &id); }
inline void DeleteRenderbuffer(GLuint id) { glDeleteRenderbuffers(1, &id); }
inline void DeleteShader(GLuint id) { glDeleteShader(id); }
inline void DeleteProgram(GLuint id) { glDeleteProgram(id); }

using Buffer = Handle<DeleteBuffer>;
using VertexArray = Handle<DeleteVertexArray>;
using Texture = Handle<DeleteTexture>;
using Framebuffer = Handle<DeleteFramebuffer>;
using Renderbuffer = Handle<DeleteRenderbuffer>;
using Shader = Handle<DeleteShader>;
using Program = Handle<DeleteProgram>;

inline Buffer MakeBuffer() { GLuint id = 0; glGenBuffers(1, &id); return Buffer(id); }
inline VertexArray MakeVertexArray() { GLuint id = 0; glGenVertexArrays(1, &id); return VertexArray(id); }
inline Framebuffer MakeFramebuffer() { GLuint id = 0; glGenFramebuffers(1, &id); return Framebuffer(id); }
inline Renderbuffer MakeRenderbuffer() { GLuint id = 0; glGenRenderbuffers(1, &id); return Renderbuffer(id); }

}  // namespace padface::synth::gl
