# Every *_test.cc here, with the analytic map fake.
file(GLOB unit_planning_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
add_executable(unit_planning ${unit_planning_sources} ${CMAKE_CURRENT_SOURCE_DIR}/fake_map.cc)
target_link_libraries(unit_planning PRIVATE glocal_planning GTest::gtest_main)
glocal_target_options(unit_planning)
gtest_discover_tests(unit_planning)
