add_executable(unit_submaps_node assembler_test.cc ../test_support.cc
  ${CMAKE_SOURCE_DIR}/tests/unit/sliding_window/test_support.cc)
target_include_directories(unit_submaps_node PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(unit_submaps_node PRIVATE glocal_submaps_node glocal_sliding_window
  glocal_sensing glocal_common_io GTest::gtest_main)
glocal_target_options(unit_submaps_node)
gtest_discover_tests(unit_submaps_node DISCOVERY_TIMEOUT 60)
