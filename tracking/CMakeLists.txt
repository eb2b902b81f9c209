# padface_tracking: face detection and landmarks (dlib), head pose (OpenCV
# solvePnP), pupils (Timm & Barth), the neutral face, PEP measurement and
# temporal filtering.
#
# pep_measure.cc is pure (padface_core + Eigen): the avatar checks use it
# without images. face_tracker.cc is the only dlib translation unit.

set(_neutral_face ${PROJECT_SOURCE_DIR}/models/neutral_face.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_neutral_face})
file(READ ${_neutral_face} PADFACE_NEUTRAL_FACE_JSON)
configure_file(src/embedded.h.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/padface_tracking_embedded.h @ONLY)

add_library(padface_tracking
  src/eye_centre.cc
  src/face_analyzer.cc
  src/face_tracker.cc
  src/head_pose.cc
  src/neutral.cc
  src/one_euro.cc
  src/pep_measure.cc
)
target_include_directories(padface_tracking
  PUBLIC include
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(padface_tracking
  PUBLIC padface_core opencv_core
  PRIVATE padface_warnings dlib::dlib Eigen3::Eigen nlohmann_json::nlohmann_json
          opencv_imgproc opencv_calib3d)

# Builds models/neutral_face.json (the stranger prior) from JAFFE.
add_executable(padface_make_neutral_prior tools/make_neutral_prior.cc)
target_link_libraries(padface_make_neutral_prior PRIVATE
  padface_tracking padface_capture padface_warnings opencv_imgproc)
