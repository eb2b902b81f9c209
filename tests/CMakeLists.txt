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
)
target_link_libraries(padface_core_tests PRIVATE
  padface_core padface_synth padface_inverse padface_test_support)
gtest_discover_tests(padface_core_tests DISCOVERY_TIMEOUT 60)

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
