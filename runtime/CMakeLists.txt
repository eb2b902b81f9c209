# padface_runtime: the product's per-frame loop between the stages and the
# apps, with no command-line dependency: the frame pipeline (tracking ->
# PEPs -> PAD), frame sinks and the one loop over a source (CSV, JSON Lines,
# .fap), the regression comparator and manifest, the replay of a clip, the
# puppeteer engine of `live` (threads, mailboxes, reconnect, typed requests,
# live sinks) and the batch runner of `analyze` (inputs, resume, jobs).
# A second front end (a Python module, an OSC sender) links this, not apps/.
# The VMC blendshape table ships compiled in (as core's models).
set(_vmc_mapping ${PROJECT_SOURCE_DIR}/models/vmc_blendshapes.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_vmc_mapping})
file(READ ${_vmc_mapping} PADFACE_VMC_MAPPING_JSON)
configure_file(src/vmc_mapping.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/padface_vmc_mapping.h @ONLY)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBLO REQUIRED IMPORTED_TARGET liblo)
find_package(glm REQUIRED)

add_library(padface_runtime STATIC
  src/batch.cc
  src/calibrate.cc
  src/estimate_rows.cc
  src/frame_pipeline.cc
  src/frame_sink.cc
  src/staged_run.cc
  src/faithful_retarget.cc
  src/puppet_state.cc
  src/puppeteer.cc
  src/regression.cc
  src/track_csv.cc
  src/vmc.cc
)
target_include_directories(padface_runtime PUBLIC include
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(padface_runtime
  PUBLIC padface_core padface_capture padface_tracking padface_inverse padface_synth
         nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt PkgConfig::LIBLO glm::glm)

# OpenLiveInput (live_input.h): a V4L2 camera or a file as the puppeteer's
# input. Apart, so that padface_runtime itself needs no V4L2 (libv4l2): a
# front end without cameras links padface_runtime alone.
add_library(padface_runtime_camera STATIC src/live_input.cc)
target_link_libraries(padface_runtime_camera PUBLIC padface_runtime padface_camera)

# The outputs that draw (analysis_outputs.h: the re-synthesised video, the
# report page with its keyframes; avatar_renders.h: `render`'s trajectory
# video, contact sheets and --peps-of; analyze_input.h: one input of
# `analyze` with all its sinks; frame_views.h: the side-by-side frame and
# the live window's panels; track_input.h: one input of `track` with its
# overlay): EGL rendering and OpenCV drawing, apart, so that
# padface_runtime itself needs neither.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
add_library(padface_runtime_render STATIC
  src/analysis_outputs.cc
  src/analyze_input.cc
  src/avatar_renders.cc
  src/render_job.cc
  src/frame_views.cc
  src/track_input.cc
)
target_include_directories(padface_runtime_render PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(padface_runtime_render
  PUBLIC padface_runtime padface_render padface_report opencv_core
  PRIVATE fmt::fmt opencv_imgproc padface_capture)

# `padface live` without its command line: the window (GLFW: keys ->
# requests, the avatar with levels of detail, the panels) and the
# no-display side-by-side video, the two LiveSinks that need GL, over the
# puppeteer engine; the keys over PuppetState (live_session.h).
add_library(padface_runtime_live STATIC src/live_loop.cc src/live_session.cc)
target_link_libraries(padface_runtime_live
  PUBLIC padface_runtime padface_runtime_camera padface_runtime_render padface_render
  PRIVATE fmt::fmt opencv_imgproc)
