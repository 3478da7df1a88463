include(GoogleTest)

add_executable(unit_common
  config_test.cc
  time_test.cc
  transform_test.cc
  yaml_config_test.cc)
target_link_libraries(unit_common PRIVATE glocal_common_io GTest::gtest_main)
glocal_target_options(unit_common)
gtest_discover_tests(unit_common)
