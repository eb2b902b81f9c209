// The OpenGL 3.3 core renderer of the avatar.
#include "padface/synth/renderer.h"

#include <opencv2/imgproc.hpp>

#include <array>
#include <cstring>
#include <glm/gtc/matrix_inverse.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <vector>

#include "gl_handles.h"

namespace padface::synth {

namespace {

const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 aPos;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in vec4 aColor;
layout(location = 3) in vec3 aAux;
uniform mat4 uModel;   // part frame -> world (pose * part, on the CPU with GLM)
uniform mat3 uNormal;  // its normal matrix, inverse transpose of the upper 3x3
uniform mat4 uView;
uniform mat4 uProj;
out vec3 vWorld;
out vec3 vNormal;
out vec4 vColor;
out vec3 vAux;
void main() {
  vec4 w = uModel * vec4(aPos, 1.0);
  vWorld = w.xyz;
  vNormal = uNormal * aNormal;
  vColor = vec4(pow(aColor.rgb, vec3(2.2)), aColor.a);   // sRGB -> linear, per vertex
  vAux = aAux;
  gl_Position = uProj * uView * w;
}
)";

const char* kFragmentShader = R"(#version 330 core
in vec3 vWorld;
in vec3 vNormal;
in vec4 vColor;
in vec3 vAux;
uniform int uMode;          // 0 head, 1 eyeball, 2 teeth, 3 tongue, 4 mouth cavity
uniform vec3 uEye;          // camera position, world
uniform vec3 uIris;         // linear RGB
uniform float uIrisCos;     // cos of the iris angular radius on the eyeball
uniform float uPupilCos;    // cos of the pupil angular radius
uniform int uSymmetric;     // 1: symmetric lights
uniform float uWrinkle[9];  // depth of each expression wrinkle (avatar.h Wrinkle)
out vec4 fragColor;

// Expression wrinkles of the head: vAux = (region + 1, mask, line coordinate).
// Returns the albedo factor (furrows darker, the skin beside them a little
// lighter) and bends the normal across the furrows.
float wrinkle(inout vec3 n) {
  int r = int(vAux.x + 0.5) - 1;
  if (r < 0 || r > 8) return 1.0;
  float w = uWrinkle[r] * clamp(vAux.y, 0.0, 1.0);
  if (w < 0.01) return 1.0;
  float c = vAux.z, f = 0.0, slope = 0.0;
  // The normal bends across each furrow along the gradient of its line
  // coordinate (on the head's surface: x, y of the head frame), its walls
  // facing into it. The coordinates grow away from the midline on both
  // sides, so that gradient's x flips with the side of the face (+1 its
  // left, +x; -1 its right). Before the eleventh round of issue 14 the bend
  // was +x on both sides and the fold a ridge: the right side's glabella
  // and crow's feet were lit as from the other side, and the nasolabial
  // fold was a ridge on the left and a furrow on the right.
  float side = (r == 4 || r == 6) ? -1.0 : 1.0;
  if (r == 1) { side = c < 0.0 ? -1.0 : 1.0; c = abs(c); }
  if (r == 0) {                   // forehead: furrows every 7 mm
    float s = c / 7.0;
    f = pow(0.5 + 0.5 * cos(6.2832 * s), 6.0);
    slope = -sin(6.2832 * s);
  } else if (r == 1) {            // glabella: two vertical furrows per side
    float s = (c - 3.0) / 3.6;
    f = (c > 1.2 && c < 8.5) ? pow(0.5 + 0.5 * cos(6.2832 * s), 2.0) : 0.0;
    // The bend only where the furrows are: ungated, it is -0.87 at the
    // midline and flips with the side there (a crease between the brows).
    slope = (c > 1.2 && c < 8.5) ? -sin(6.2832 * s) : 0.0;
  } else if (r == 2) {            // nose: short furrows every 2.6 mm
    float s = c / 2.6;
    f = pow(0.5 + 0.5 * cos(6.2832 * s), 4.0);
    slope = -sin(6.2832 * s);
  } else if (r <= 4) {            // crow's feet: a fan of lines (angle in radians)
    float s = c / 0.42;
    f = abs(c) < 0.9 ? pow(0.5 + 0.5 * cos(6.2832 * s), 3.0) : 0.0;
    slope = -sin(6.2832 * s);
  } else if (r == 7) {            // brow shadow: the socket darkens, most just under the brow
    return 1.0 - 0.45 * w * smoothstep(2.0, 12.0, c);
  } else if (r == 8) {            // pressed lips: darker, most toward the seam (c = lip t)
    return 1.0 - 0.6 * w * (1.0 - 0.5 * smoothstep(0.0, 1.0, c));
  } else {                        // nasolabial: one fold, its walls facing into it
    f = 0.7 * exp(-c * c / (2.0 * 1.7 * 1.7));
    slope = -0.6 * clamp(c / 3.0, -1.0, 1.0) * exp(-c * c / 24.0);
  }
  vec3 across = vec3(0.0, 1.0, 0.0);                         // forehead, nose: c ~ height
  if (r == 1) across = vec3(side, 0.0, 0.0);                 // glabella: c = |x|
  else if (r == 3 || r == 4)                                 // crow's feet: c = the fan's angle
    across = vec3(-sin(c) * side, cos(c), 0.0);
  else if (r == 5 || r == 6)                                 // nasolabial: c across the fold line
    across = vec3(0.935 * side, 0.354, 0.0);
  n = normalize(n + across * (0.35 * w * slope));
  return 1.0 - 0.42 * w * f;
}

vec3 toLinear(vec3 c) { return pow(c, vec3(2.2)); }

vec3 shade(vec3 albedo, vec3 n, float spec, float shininess, float wrap) {
  vec3 v = normalize(uEye - vWorld);
  vec3 lk = normalize(vec3(-0.45, 0.55, 0.75));   // key, upper left (viewer's left)
  vec3 lf = normalize(vec3(0.65, 0.05, 0.55));    // fill, right
  if (uSymmetric == 1) {
    lk = normalize(vec3(0.0, 0.55, 0.85));
    lf = normalize(vec3(0.0, -0.2, 1.0));
  }
  vec3 lr = normalize(vec3(0.2, 0.5, -0.8));      // rim, behind
  vec3 ck = vec3(1.00, 0.95, 0.88) * 1.25;
  vec3 cf = vec3(0.70, 0.78, 0.95) * 0.40;
  vec3 cr = vec3(0.9, 0.9, 1.0) * 0.9;
  float dk = max(0.0, (dot(n, lk) + wrap) / (1.0 + wrap));
  float df = max(0.0, (dot(n, lf) + wrap) / (1.0 + wrap));
  float dr = pow(1.0 - max(0.0, dot(n, v)), 3.0) * max(0.0, dot(n, lr) + 0.4);
  vec3 amb = mix(vec3(0.16, 0.14, 0.13), vec3(0.22, 0.25, 0.30), 0.5 + 0.5 * n.y);
  vec3 c = albedo * (amb + ck * dk + cf * df) + cr * dr * albedo;
  vec3 hk = normalize(lk + v), hf = normalize(lf + v);
  float s = pow(max(0.0, dot(n, hk)), shininess) * 1.0 + pow(max(0.0, dot(n, hf)), shininess) * 0.35;
  c += spec * s * vec3(1.0) * (shininess + 8.0) / 40.0;
  return c;
}

void main() {
  vec3 n = normalize(vNormal);
  vec3 lin;
  if (uMode == 0) {
    if (!gl_FrontFacing) {          // inside of the head seen through the mouth or lids
      fragColor = vec4(pow(vec3(0.05, 0.012, 0.015), vec3(1.0 / 2.2)), 1.0);
      return;
    }
    float spec = vColor.a;
    float fold = wrinkle(n);
    lin = shade(vColor.rgb * fold, n, spec * 0.35 * fold, mix(12.0, 40.0, spec), 0.35);
  } else if (uMode == 1) {
    vec3 a = normalize(vAux);
    vec3 sclera = toLinear(vec3(0.82, 0.80, 0.78));
    float ang = acos(clamp(a.z, -1.0, 1.0));
    float iris_ang = acos(uIrisCos), pupil_ang = acos(uPupilCos);
    float phi = atan(a.y, a.x);
    float stria = 0.75 + 0.25 * sin(phi * 23.0) * sin(phi * 7.0 + ang * 40.0);
    float radial = clamp((ang - pupil_ang) / max(1e-3, iris_ang - pupil_ang), 0.0, 1.0);
    vec3 iris = toLinear(uIris) * mix(0.55, 1.15, radial) * stria;
    iris = mix(iris, toLinear(vec3(0.85, 0.65, 0.35)) * 0.5, 0.35 * (1.0 - smoothstep(0.0, 0.35, radial)));
    float limbal = smoothstep(iris_ang - 0.05, iris_ang, ang);
    vec3 c = mix(iris, toLinear(vec3(0.12, 0.12, 0.16)), limbal * 0.8);
    c = mix(c, sclera, smoothstep(iris_ang, iris_ang + 0.025, ang));
    c = mix(toLinear(vec3(0.02)), c, smoothstep(pupil_ang - 0.015, pupil_ang + 0.015, ang));
    // Sclera darker toward the eyeball's sides (shadowed by the lids).
    c *= mix(0.35, 1.0, smoothstep(0.55, 0.98, a.z));
    lin = shade(c, n, 0.5, 400.0, 0.1);   // a small catch light, not a white patch
  } else if (uMode == 2) {
    float u = vAux.x, h = vAux.y;
    float t = (u + 1.0) * 6.0;   // 12 teeth
    float edge = abs(fract(t) - 0.5) * 2.0;
    vec3 tooth = toLinear(vec3(0.95, 0.93, 0.86)) * mix(1.0, 0.55, smoothstep(0.82, 1.0, edge));
    vec3 gum = toLinear(vec3(0.78, 0.38, 0.40));
    vec3 c = mix(gum, tooth, smoothstep(0.12, 0.22, h));
    c *= mix(1.0, 0.25, smoothstep(0.2, 0.9, abs(u)));   // deeper in the mouth: darker
    lin = shade(c, n, 0.6, 50.0, 0.2) * 0.8;
  } else if (uMode == 3) {
    lin = shade(vColor.rgb, n, 0.4, 30.0, 0.3) * 0.45;
  } else {
    lin = vColor.rgb * 0.35;
  }
  fragColor = vec4(pow(max(lin, vec3(0.0)), vec3(1.0 / 2.2)), 1.0);
}
)";

const char* kBackgroundVS = R"(#version 330 core
out float vY;
void main() {
  vec2 p = vec2((gl_VertexID == 1) ? 3.0 : -1.0, (gl_VertexID == 2) ? 3.0 : -1.0);
  vY = p.y * 0.5 + 0.5;
  gl_Position = vec4(p, 0.999, 1.0);
}
)";
const char* kBackgroundFS = R"(#version 330 core
in float vY;
uniform vec3 uTop;
uniform vec3 uBottom;
out vec4 fragColor;
void main() { fragColor = vec4(mix(uBottom, uTop, clamp(vY, 0.0, 1.0)), 1.0); }
)";

Expected<gl::Shader> Compile(GLenum type, const char* src) {
  gl::Shader s(glCreateShader(type));
  glShaderSource(s.get(), 1, &src, nullptr);
  glCompileShader(s.get());
  GLint ok = 0;
  glGetShaderiv(s.get(), GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(s.get(), sizeof log, nullptr, log);
    return Error{std::string("shader compile failed: ") + log};
  }
  return s;
}

Expected<gl::Program> Link(const char* vs, const char* fs) {
  auto v = Compile(GL_VERTEX_SHADER, vs);
  if (!v) return v.error();
  auto f = Compile(GL_FRAGMENT_SHADER, fs);
  if (!f) return f.error();
  gl::Program p(glCreateProgram());
  glAttachShader(p.get(), v->get());
  glAttachShader(p.get(), f->get());
  glLinkProgram(p.get());
  GLint ok = 0;
  glGetProgramiv(p.get(), GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetProgramInfoLog(p.get(), sizeof log, nullptr, log);
    return Error{std::string("shader link failed: ") + log};
  }
  return p;
}

struct GpuPart {
  gl::VertexArray vao;
  gl::Buffer dynamic_vbo;  // positions + normals, interleaved 6 floats
  gl::Buffer static_vbo;   // colour (4) + aux (3)
  gl::Buffer ebo;
  GLsizei index_count = 0;
  int mode = 0;
  gl::Buffer interior_ebo;      // head only: triangles whose inside can show
  GLsizei interior_count = 0;
};

}  // namespace

struct Renderer::Impl {
  const Avatar* avatar = nullptr;
  RenderOptions options;
  gl::Program program, background;
  gl::VertexArray empty_vao;
  std::array<GpuPart, kPartCount> parts;
  gl::Framebuffer msaa_fbo, resolve_fbo;
  gl::Renderbuffer msaa_color, msaa_depth, resolve_color;
  int width = 0, height = 0, samples = 1;
  std::vector<float> scratch;

  GLint loc(const char* name) const { return glGetUniformLocation(program.get(), name); }

  Status EnsureTargets(int w, int h) {
    if (w == width && h == height && msaa_fbo) return Status::Ok();
    width = w;
    height = h;
    msaa_fbo = gl::MakeFramebuffer();
    resolve_fbo = gl::MakeFramebuffer();
    msaa_color = gl::MakeRenderbuffer();
    msaa_depth = gl::MakeRenderbuffer();
    resolve_color = gl::MakeRenderbuffer();
    glBindRenderbuffer(GL_RENDERBUFFER, msaa_color.get());
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, w, h);
    glBindRenderbuffer(GL_RENDERBUFFER, msaa_depth.get());
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT24, w, h);
    glBindFramebuffer(GL_FRAMEBUFFER, msaa_fbo.get());
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msaa_color.get());
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, msaa_depth.get());
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      return Error{"multisampled framebuffer incomplete"};
    glBindRenderbuffer(GL_RENDERBUFFER, resolve_color.get());
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
    glBindFramebuffer(GL_FRAMEBUFFER, resolve_fbo.get());
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, resolve_color.get());
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      return Error{"resolve framebuffer incomplete"};
    return Status::Ok();
  }

  void UploadDynamic(GpuPart& gp, const std::vector<Eigen::Vector3f>& pos,
                     const std::vector<Eigen::Vector3f>& nrm, bool first) {
    scratch.resize(pos.size() * 6);
    for (size_t v = 0; v < pos.size(); ++v) {
      std::memcpy(&scratch[6 * v], pos[v].data(), 3 * sizeof(float));
      std::memcpy(&scratch[6 * v + 3], nrm[v].data(), 3 * sizeof(float));
    }
    glBindBuffer(GL_ARRAY_BUFFER, gp.dynamic_vbo.get());
    if (first)
      glBufferData(GL_ARRAY_BUFFER, scratch.size() * sizeof(float), scratch.data(), GL_DYNAMIC_DRAW);
    else
      glBufferSubData(GL_ARRAY_BUFFER, 0, scratch.size() * sizeof(float), scratch.data());
  }
};

Renderer::Renderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;
Renderer::~Renderer() = default;

std::string Renderer::GlDescription() {
  const char* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const char* v = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  return std::string(r ? r : "?") + ", " + (v ? v : "?");
}

Expected<Renderer> Renderer::Create(const Avatar& avatar, const RenderOptions& options) {
  GLint major = 0, minor = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  if (major * 10 + minor < 33)
    return Error{"OpenGL 3.3 core required, the current context has " + std::to_string(major) +
                 "." + std::to_string(minor) + " (is a context current?)"};
  auto impl = std::make_unique<Impl>();
  impl->avatar = &avatar;
  impl->options = options;
  auto prog = Link(kVertexShader, kFragmentShader);
  if (!prog) return prog.error();
  impl->program = std::move(*prog);
  auto bg = Link(kBackgroundVS, kBackgroundFS);
  if (!bg) return bg.error();
  impl->background = std::move(*bg);
  impl->empty_vao = gl::MakeVertexArray();
  GLint max_samples = 1;
  glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
  impl->samples = std::max(1, std::min(options.samples, static_cast<int>(max_samples)));

  const int modes[kPartCount] = {0, 1, 1, 2, 2, 3, 4};
  for (int k = 0; k < kPartCount; ++k) {
    const MeshPart& m = avatar.part(static_cast<PartId>(k));
    GpuPart& gp = impl->parts[k];
    gp.mode = modes[k];
    gp.vao = gl::MakeVertexArray();
    gp.dynamic_vbo = gl::MakeBuffer();
    gp.static_vbo = gl::MakeBuffer();
    gp.ebo = gl::MakeBuffer();
    glBindVertexArray(gp.vao.get());
    impl->UploadDynamic(gp, m.positions, m.normals, true);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                          reinterpret_cast<void*>(3 * sizeof(float)));
    glEnableVertexAttribArray(0);
    glEnableVertexAttribArray(1);
    std::vector<float> st(m.positions.size() * 7);
    for (size_t v = 0; v < m.positions.size(); ++v) {
      std::memcpy(&st[7 * v], m.colors[v].data(), 4 * sizeof(float));
      std::memcpy(&st[7 * v + 4], m.aux[v].data(), 3 * sizeof(float));
    }
    glBindBuffer(GL_ARRAY_BUFFER, gp.static_vbo.get());
    glBufferData(GL_ARRAY_BUFFER, st.size() * sizeof(float), st.data(), GL_STATIC_DRAW);
    glVertexAttribPointer(2, 4, GL_FLOAT, GL_FALSE, 7 * sizeof(float), nullptr);
    glVertexAttribPointer(3, 3, GL_FLOAT, GL_FALSE, 7 * sizeof(float),
                          reinterpret_cast<void*>(4 * sizeof(float)));
    glEnableVertexAttribArray(2);
    glEnableVertexAttribArray(3);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, gp.ebo.get());
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, m.indices.size() * sizeof(std::uint32_t),
                 m.indices.data(), GL_STATIC_DRAW);
    gp.index_count = static_cast<GLsizei>(m.indices.size());
    if (k == static_cast<int>(PartId::kHead)) {
      // The inside of the skin can only be seen through the mouth and the lid
      // gaps: keep the triangles near them for the back-face pass.
      const Eigen::Vector3f mouth = *avatar.FdpPosition(avatar.NeutralFrame(), "2.2");
      std::vector<std::uint32_t> inner;
      for (size_t t = 0; t + 2 < m.indices.size(); t += 3) {
        const Eigen::Vector3f& p = m.positions[m.indices[t]];
        const bool near = (p - mouth).norm() < 45.f || (p - avatar.eye_centre(0)).norm() < 26.f ||
                          (p - avatar.eye_centre(1)).norm() < 26.f;
        if (near) inner.insert(inner.end(), {m.indices[t], m.indices[t + 1], m.indices[t + 2]});
      }
      gp.interior_ebo = gl::MakeBuffer();
      glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, gp.interior_ebo.get());
      glBufferData(GL_ELEMENT_ARRAY_BUFFER, inner.size() * sizeof(std::uint32_t), inner.data(),
                   GL_STATIC_DRAW);
      gp.interior_count = static_cast<GLsizei>(inner.size());
      glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, gp.ebo.get());  // the VAO keeps the full list
    }
    glBindVertexArray(0);
  }
  if (glGetError() != GL_NO_ERROR) return Error{"OpenGL error while uploading the avatar"};
  return Renderer(std::move(impl));
}

Status Renderer::Draw(const AvatarFrame& frame, const Camera& camera) {
  Impl& im = *impl_;
  const int w = camera.options().width, h = camera.options().height;
  if (w < 8 || h < 8 || w > 8192 || h > 8192) return Error{"image size must be in 8..8192"};
  if (frame.head_positions.size() != im.avatar->part(PartId::kHead).positions.size())
    return Error{"AvatarFrame does not belong to this renderer's avatar"};
  Status s = im.EnsureTargets(w, h);
  if (!s) return s;
  im.UploadDynamic(im.parts[0], frame.head_positions, frame.head_normals, false);

  glBindFramebuffer(GL_FRAMEBUFFER, im.msaa_fbo.get());
  glViewport(0, 0, w, h);
  glDisable(GL_CULL_FACE);
  glClearColor(0, 0, 0, 1);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  // Background gradient.
  glDisable(GL_DEPTH_TEST);
  glUseProgram(im.background.get());
  auto srgb = im.options.background_top;
  glUniform3f(glGetUniformLocation(im.background.get(), "uTop"), srgb.x(), srgb.y(), srgb.z());
  srgb = im.options.background_bottom;
  glUniform3f(glGetUniformLocation(im.background.get(), "uBottom"), srgb.x(), srgb.y(), srgb.z());
  glBindVertexArray(im.empty_vao.get());
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);

  glUseProgram(im.program.get());
  glUniformMatrix4fv(im.loc("uView"), 1, GL_FALSE, glm::value_ptr(camera.gl_view()));
  glUniformMatrix4fv(im.loc("uProj"), 1, GL_FALSE, glm::value_ptr(camera.gl_projection()));
  glUniform3fv(im.loc("uEye"), 1, glm::value_ptr(camera.gl_eye_position_world()));
  const Eigen::Vector3f iris = im.options.iris_colour;
  glUniform3f(im.loc("uIris"), iris.x(), iris.y(), iris.z());
  glUniform1i(im.loc("uSymmetric"), im.options.symmetric_lights ? 1 : 0);
  glUniform1fv(im.loc("uWrinkle"), kWrinkleCount, frame.wrinkles.data());
  // The drawn iris is a little larger than the lid opening (the lids cover
  // its top and bottom, as on most faces); FAPU IRISD0 is measured from the
  // lids (3.1.y - 3.3.y), as the standard defines it.
  const float iris_sin = std::min(0.8f, (im.avatar->iris_radius() + 1.0f) / im.avatar->eyeball_radius());
  const float pupil_sin0 = 0.42f * iris_sin;
  // Draw order for early depth rejection: the skin's front faces first (they
  // hide most of everything else), then the closed rigid parts with back-face
  // culling, then the skin's back faces (the dark inside seen through the
  // mouth and the lid gaps), which mostly fail the depth test.
  auto draw_part = [&](int k, bool interior = false) {
    GpuPart& gp = im.parts[k];
    // The part's frame (CPU-side geometry, Eigen; column-major like GLM) posed by the camera.
    const glm::mat4 model =
        camera.gl_model() * glm::make_mat4(frame.part_transforms[k].matrix().data());
    const glm::mat3 normal = glm::inverseTranspose(glm::mat3(model));
    glUniformMatrix4fv(im.loc("uModel"), 1, GL_FALSE, glm::value_ptr(model));
    glUniformMatrix3fv(im.loc("uNormal"), 1, GL_FALSE, glm::value_ptr(normal));
    glUniform1i(im.loc("uMode"), gp.mode);
    const float ps = k == static_cast<int>(PartId::kEyeR) ? frame.pupil_scale_r : frame.pupil_scale_l;
    const float psin = std::min(0.95f * iris_sin, pupil_sin0 * ps);
    glUniform1f(im.loc("uIrisCos"), std::sqrt(1.f - iris_sin * iris_sin));
    glUniform1f(im.loc("uPupilCos"), std::sqrt(1.f - psin * psin));
    glBindVertexArray(gp.vao.get());
    if (interior) {
      glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, gp.interior_ebo.get());
      glDrawElements(GL_TRIANGLES, gp.interior_count, GL_UNSIGNED_INT, nullptr);
      glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, gp.ebo.get());
    } else {
      glDrawElements(GL_TRIANGLES, gp.index_count, GL_UNSIGNED_INT, nullptr);
    }
  };
  glEnable(GL_CULL_FACE);
  glFrontFace(GL_CCW);
  glCullFace(GL_BACK);
  draw_part(static_cast<int>(PartId::kHead));
  for (int k = 1; k < kPartCount; ++k) {
    // The mouth cavity is seen from inside: draw both faces; teeth bands are open tubes.
    const bool closed = k == static_cast<int>(PartId::kEyeL) || k == static_cast<int>(PartId::kEyeR) ||
                        k == static_cast<int>(PartId::kTongue);
    if (closed) glEnable(GL_CULL_FACE); else glDisable(GL_CULL_FACE);
    draw_part(k);
  }
  glEnable(GL_CULL_FACE);
  glCullFace(GL_FRONT);
  draw_part(static_cast<int>(PartId::kHead), /*interior=*/true);
  glCullFace(GL_BACK);
  glDisable(GL_CULL_FACE);
  glBindVertexArray(0);
  // Resolve.
  glBindFramebuffer(GL_READ_FRAMEBUFFER, im.msaa_fbo.get());
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, im.resolve_fbo.get());
  glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  const GLenum err = glGetError();
  if (err != GL_NO_ERROR) return Error{"OpenGL error " + std::to_string(err) + " while drawing"};
  return Status::Ok();
}

Expected<cv::Mat> Renderer::ReadImage() const {
  const Impl& im = *impl_;
  if (!im.resolve_fbo) return Error{"nothing drawn yet"};
  cv::Mat rgba(im.height, im.width, CV_8UC4);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, im.resolve_fbo.get());
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, im.width, im.height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  if (glGetError() != GL_NO_ERROR) return Error{"glReadPixels failed"};
  cv::Mat bgr;
  cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
  cv::flip(bgr, bgr, 0);  // GL rows are bottom-up
  return bgr;
}

void Renderer::BlitToDefault(int width, int height) const {
  const Impl& im = *impl_;
  glBindFramebuffer(GL_READ_FRAMEBUFFER, im.resolve_fbo.get());
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  glViewport(0, 0, width, height);
  glClearColor(0, 0, 0, 1);
  glClear(GL_COLOR_BUFFER_BIT);
  // Keep the aspect ratio.
  const double s = std::min(static_cast<double>(width) / im.width, static_cast<double>(height) / im.height);
  const int w = static_cast<int>(im.width * s), h = static_cast<int>(im.height * s);
  const int x0 = (width - w) / 2, y0 = (height - h) / 2;
  glBlitFramebuffer(0, 0, im.width, im.height, x0, y0, x0 + w, y0 + h, GL_COLOR_BUFFER_BIT, GL_LINEAR);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

Expected<cv::Mat> Renderer::ReadDefault(int width, int height) const {
  cv::Mat rgba(height, width, CV_8UC4);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  glReadBuffer(GL_BACK);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
  if (glGetError() != GL_NO_ERROR) return Error{"glReadPixels (default framebuffer) failed"};
  cv::Mat bgr;
  cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
  cv::flip(bgr, bgr, 0);
  return bgr;
}

Expected<HeadlessRenderer> HeadlessRenderer::Create(const Avatar& avatar,
                                                    const RenderOptions& options) {
  auto ctx = CreateHeadlessContext();
  if (!ctx) return ctx.error();
  auto r = Renderer::Create(avatar, options);
  if (!r) return r.error();
  return HeadlessRenderer(&avatar, std::move(*ctx), std::make_unique<Renderer>(std::move(*r)));
}

Expected<cv::Mat> HeadlessRenderer::Render(const AvatarFrame& frame, const Camera& camera) {
  Status s = context_->MakeCurrent();
  if (!s) return s.error();
  s = renderer_->Draw(frame, camera);
  if (!s) return s.error();
  return renderer_->ReadImage();
}

Expected<cv::Mat> HeadlessRenderer::Render(const Faps& faps, const Camera& camera) {
  avatar_->Deform(faps, &frame_);
  return Render(frame_, camera);
}

}  // namespace padface::synth
