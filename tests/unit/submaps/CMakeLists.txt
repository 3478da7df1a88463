include(GoogleTest)

# Every *_test.cc here, plus the shared support (and the sliding window's, for the maze flight).
file(GLOB unit_submaps_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
add_executable(unit_submaps ${unit_submaps_sources} test_support.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/../sliding_window/test_support.cc)
find_package(Ceres 2.1 REQUIRED)
target_link_libraries(unit_submaps PRIVATE glocal_submaps glocal_sliding_window glocal_sensing
  glocal_common_io Ceres::ceres GTest::gtest_main)
target_compile_definitions(unit_submaps PRIVATE GLOCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
glocal_target_options(unit_submaps)
gtest_discover_tests(unit_submaps DISCOVERY_TIMEOUT 60)

# The node's pieces that need the wire types (kept apart so the core tests build without DDS).
add_subdirectory(node)
