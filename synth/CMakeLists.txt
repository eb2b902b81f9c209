# padface_synth: the forward model (PAD -> PEP -> FAP) and the avatar's CPU
# half: procedural head mesh, FAP deformation, camera and landmark
# projection. No GL, no OpenCV: testable anywhere.
add_library(padface_synth
  src/forward.cc
  src/avatar_build.cc
  src/avatar_deform.cc
  src/camera.cc
)
target_include_directories(padface_synth PUBLIC include)
# GLM: the camera's matrices, the ones the renderer uploads (header-only).
find_package(glm REQUIRED)
target_link_libraries(padface_synth PUBLIC padface_core Eigen3::Eigen glm::glm)

# padface_render: the GL half: OpenGL 3.3 core renderer with move-only RAII
# handles, EGL surfaceless (headless) and GLFW window contexts, PNG and video
# export (padface_capture's codecs: no OpenCV videoio / imgcodecs).
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(glfw3 3.3 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
add_library(padface_render
  src/gl_context.cc
  src/renderer.cc
  src/export.cc
  src/window_image.cc
)
target_include_directories(padface_render PUBLIC include PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(padface_render
  PUBLIC padface_synth padface_capture opencv_core opencv_imgproc
  PRIVATE OpenGL::OpenGL OpenGL::EGL glfw)

# padface_gltf: the avatar as glTF 2.0 with a morph target per FAP
# (tinygltf, Debian's libtinygltf-dev), for `padface export-avatar`.

add_library(padface_gltf src/gltf.cc)
target_include_directories(padface_gltf PUBLIC include)
target_link_libraries(padface_gltf PUBLIC padface_synth PRIVATE TinyGLTF::TinyGLTF padface_warnings)
