add_executable(unit_app config_files_test.cc replay_test.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/../frontiers/synthetic_maps.cc)
target_link_libraries(unit_app PRIVATE glocal_launcher GTest::gtest_main)
target_compile_definitions(unit_app PRIVATE GLOCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
glocal_target_options(unit_app)
gtest_discover_tests(unit_app PROPERTIES ENVIRONMENT GLOCAL_DDS_DOMAIN=102 TIMEOUT 60)
