add_executable(unit_evaluation
  coverage_test.cc
  grid_test.cc
  reachable_test.cc
  run_record_test.cc
  scripts_test.cc
  test_support.cc
  trajectory_test.cc)
target_link_libraries(unit_evaluation PRIVATE glocal_evaluation nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(unit_evaluation PRIVATE
  GLOCAL_EVALUATION_SCRIPTS_DIR="${GLOCAL_EVALUATION_SCRIPTS_DIR}")
glocal_target_options(unit_evaluation)
gtest_discover_tests(unit_evaluation PROPERTIES TIMEOUT 120)
