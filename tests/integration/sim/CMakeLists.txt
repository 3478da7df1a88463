# Simulator + route planner + evaluator through the launcher. Domains 200..209 belong to sim/.
add_executable(integration_sim sim_test.cc)
target_link_libraries(integration_sim PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json)
target_include_directories(integration_sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../launcher)
target_compile_definitions(integration_sim PRIVATE
  GLOCAL_LAUNCHER="$<TARGET_FILE:glocal>"
  GLOCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  GLOCAL_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(integration_sim glocal glocal_processes)
glocal_target_options(integration_sim)

glocal_gtest_case(integration_sim integration.sim.room SimRun.RoomRouteFlightWritesACompleteRunRecord 200 600)
glocal_gtest_case(integration_sim integration.sim.reproducible SimRun.SameSeedSameTrajectoryInEveryLayout 201 900)
glocal_gtest_case(integration_sim integration.sim.collision SimRun.FlyingIntoThePillarIsACollisionThatEndsTheRun 202 600)
glocal_gtest_case(integration_sim integration.sim.no_collision SimRun.FlyingPastTheWallIsNoCollision 203 600)
glocal_gtest_case(integration_sim integration.sim.bad_world SimBadWorld.* 204 600)
