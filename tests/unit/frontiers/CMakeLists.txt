include(GoogleTest)

# Every *_test.cc here, with the sliding window's support (the maze flight's submaps).
file(GLOB unit_frontiers_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
list(APPEND unit_frontiers_sources ${CMAKE_CURRENT_SOURCE_DIR}/synthetic_maps.cc)
add_executable(unit_frontiers ${unit_frontiers_sources}
  ${CMAKE_CURRENT_SOURCE_DIR}/../sliding_window/test_support.cc)
target_link_libraries(unit_frontiers PRIVATE glocal_frontiers glocal_sliding_window glocal_sensing
  glocal_common_io GTest::gtest_main)
target_compile_definitions(unit_frontiers PRIVATE GLOCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
glocal_target_options(unit_frontiers)
gtest_discover_tests(unit_frontiers DISCOVERY_TIMEOUT 60)
