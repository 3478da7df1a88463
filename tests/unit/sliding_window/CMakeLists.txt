include(GoogleTest)

add_executable(unit_sliding_window
  bad_input_test.cc
  config_test.cc
  esdf_test.cc
  exactness_test.cc
  expiry_test.cc
  memory_test.cc
  submap_test.cc
  test_support.cc)
target_link_libraries(unit_sliding_window PRIVATE glocal_sliding_window glocal_sensing
  glocal_common_io GTest::gtest_main)
target_compile_definitions(unit_sliding_window PRIVATE GLOCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
glocal_target_options(unit_sliding_window)
gtest_discover_tests(unit_sliding_window)
