# The frontier service through the launcher in maze runs, lockstep and paced by the wall clock
# (with this test process asking for paths). Domains 220..224 belong to frontiers/.
add_executable(integration_frontiers frontiers_test.cc)
target_link_libraries(integration_frontiers PRIVATE glocal_transport GTest::gtest_main
  nlohmann_json::nlohmann_json)
target_include_directories(integration_frontiers PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../launcher)
target_compile_definitions(integration_frontiers PRIVATE
  GLOCAL_LAUNCHER="$<TARGET_FILE:glocal>"
  GLOCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  GLOCAL_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(integration_frontiers glocal glocal_processes)
glocal_target_options(integration_frontiers)

glocal_gtest_case(integration_frontiers integration.frontiers.maze
  FrontiersRun.MazeFlightHasFrontiersTheSameInEveryRun 220 900)
glocal_gtest_case(integration_frontiers integration.frontiers.paths
  FrontiersRun.PathRequestsAreAnsweredWhileTheMazeIsExplored 221 600)
