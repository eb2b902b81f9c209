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
