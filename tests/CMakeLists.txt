include(GoogleTest)

# Shared by every test executable: the data root and the source root.
add_library(padface_test_support INTERFACE)
target_compile_definitions(padface_test_support INTERFACE
  PADFACE_TEST_DATA_ROOT="${PADFACE_DATA_ROOT}"
  PADFACE_TEST_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
target_include_directories(padface_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(padface_test_support INTERFACE GTest::gtest_main)

# Foundation: core types, model files, forward model, fitting.
add_executable(padface_core_tests
  core_test.cc
  fap_file_test.cc
  forward_fit_test.cc
  model_files_test.cc
  protocol_test.cc
  svg_plot_test.cc
)
target_link_libraries(padface_core_tests PRIVATE
  padface_core padface_synth padface_inverse padface_report padface_test_support
  nlohmann_json::nlohmann_json)
gtest_discover_tests(padface_core_tests DISCOVERY_TIMEOUT 60)

# The CLI end to end: outputs and exit codes.
add_test(NAME cli.foundation
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:padface> ${PROJECT_SOURCE_DIR})

# The V4L2 camera through a fake device (no camera or V4L2 in this kernel).
add_executable(padface_camera_tests
  fake_v4l2_device.cc
  v4l2_camera_test.cc
)
target_link_libraries(padface_camera_tests PRIVATE
  padface_camera padface_test_support opencv_imgproc opencv_imgcodecs)
gtest_discover_tests(padface_camera_tests DISCOVERY_TIMEOUT 60)

# The pseudo expression database (JAFFE), calibration and the model recipe.
add_executable(padface_database_tests database_test.cc)
target_link_libraries(padface_database_tests PRIVATE
  padface_database padface_inverse padface_test_support opencv_imgcodecs)
gtest_discover_tests(padface_database_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# Inverse: the Ceres PAD estimator, its temporal filter and `padface estimate`.
add_executable(padface_inverse_tests
  inverse_estimator_test.cc
  inverse_cli_test.cc
)
target_link_libraries(padface_inverse_tests PRIVATE
  padface_core padface_synth padface_inverse padface_test_support)
target_compile_definitions(padface_inverse_tests PRIVATE PADFACE_BIN="$<TARGET_FILE:padface>")
add_dependencies(padface_inverse_tests padface)
gtest_discover_tests(padface_inverse_tests DISCOVERY_TIMEOUT 60)

# Tracking: capture, landmarks, head pose, neutral, PEPs (unit tests need no
# data; tracking_data_test.cc skips without ../shared/data).
add_executable(padface_tracking_tests
  tracking_test.cc
  tracking_data_test.cc
)
target_link_libraries(padface_tracking_tests PRIVATE
  padface_tracking padface_capture padface_synth padface_test_support
  opencv_imgproc opencv_imgcodecs opencv_videoio)
gtest_discover_tests(padface_tracking_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# `padface track` end to end (runs the built binary).
add_executable(padface_tracking_cli_tests tracking_cli_test.cc)
target_link_libraries(padface_tracking_cli_tests PRIVATE
  padface_test_support opencv_core opencv_imgcodecs opencv_videoio)
target_compile_definitions(padface_tracking_cli_tests PRIVATE
  PADFACE_BINARY="$<TARGET_FILE:padface>")
add_dependencies(padface_tracking_cli_tests padface)
gtest_discover_tests(padface_tracking_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
