# padface_synth: the forward model (PAD -> PEP -> FAP). The avatar mesh, FAP
# deformation and the OpenGL renderer join it in the avatar issue.
add_library(padface_synth
  src/forward.cc
)
target_include_directories(padface_synth PUBLIC include)
target_link_libraries(padface_synth PUBLIC padface_core)
