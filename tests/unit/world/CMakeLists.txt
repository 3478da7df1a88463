include(GoogleTest)

add_executable(unit_world
  config_test.cc
  generators_test.cc
  mesh_index_test.cc
  mesh_test.cc
  world_test.cc)
target_link_libraries(unit_world PRIVATE glocal_world GTest::gtest_main)
glocal_target_options(unit_world)
gtest_discover_tests(unit_world)
