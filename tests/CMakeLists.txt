include(GoogleTest)
add_executable(padface_unit_tests
  core_test.cc
)
target_link_libraries(padface_unit_tests PRIVATE padface_core padface_synth padface_inverse GTest::gtest_main)
gtest_discover_tests(padface_unit_tests)
