# padface_tracking: face detection and landmarks (dlib), head pose (OpenCV
# solvePnP), pupils (Timm & Barth), the neutral face, PEP measurement and
# temporal filtering.
#
# pep_measure.cc is pure (padface_core + Eigen): the avatar checks use it
# without images. face_tracker.cc (the HOG detector) and shape_model.cc (the
# shape predictor's header only) are the dlib translation units.

set(_neutral_face ${PROJECT_SOURCE_DIR}/models/neutral_face.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_neutral_face})
file(READ ${_neutral_face} PADFACE_NEUTRAL_FACE_JSON)
set(_stranger_neutral ${PROJECT_SOURCE_DIR}/models/stranger_neutral.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_stranger_neutral})
file(READ ${_stranger_neutral} PADFACE_STRANGER_NEUTRAL_JSON)
configure_file(src/embedded.h.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/padface_tracking_embedded.h @ONLY)

add_library(padface_tracking
  src/eye_centre.cc
  src/face_analyzer.cc
  src/face_observation.cc
  src/face_tracker.cc
  src/head_pose.cc
  src/linear_warp.cc
  src/lips_apart.cc
  src/neutral.cc
  src/one_euro.cc
  src/pep_measure.cc
  src/shape_model.cc
  src/stranger_model.cc
  src/tracking_policy.cc
)
target_include_directories(padface_tracking
  PUBLIC include
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(padface_tracking
  PUBLIC padface_core opencv_core
  PRIVATE padface_warnings dlib::dlib Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt
          opencv_imgproc opencv_calib3d)

# The eye-centre objective's AVX path gives the scalar loop's bits only if
# neither loop is contracted into fused multiply-adds (tracking/src/eye_centre.cc):
# kept so under -march=native or -mfma in CXXFLAGS too.
set_source_files_properties(src/eye_centre.cc PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")

# Builds models/neutral_face.json (the stranger prior) from JAFFE.
add_executable(padface_make_neutral_prior tools/make_neutral_prior.cc)
target_link_libraries(padface_make_neutral_prior PRIVATE
  padface_tracking padface_capture padface_warnings opencv_imgproc)

# dlib's shape predictor and HOG scanner are header templates compiled into
# face_tracker.cc; with -O3 and AVX2 they run ~2.3x faster. Enabled only when the build
# machine's CPU has AVX2 (the binary is meant for the machine it is built on;
# set PADFACE_TRACKING_AVX2=OFF for a portable build).
include(CheckCXXSourceRuns)
check_cxx_source_runs("int main() { return __builtin_cpu_supports(\"avx2\") && __builtin_cpu_supports(\"fma\") ? 0 : 1; }"
                      PADFACE_CPU_HAS_AVX2)
option(PADFACE_TRACKING_AVX2 "Compile the dlib translation unit with -O3 and AVX2/FMA" ${PADFACE_CPU_HAS_AVX2})
if(PADFACE_TRACKING_AVX2)
  set_source_files_properties(src/face_tracker.cc src/shape_model.cc
                              PROPERTIES COMPILE_OPTIONS "-O3;-mavx2;-mfma")
endif()
