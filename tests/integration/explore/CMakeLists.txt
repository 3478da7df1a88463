# The closed loop through the launcher: the shipped room mission explored autonomously.
# Domains 230..234 belong to explore/.
add_executable(integration_explore explore_test.cc)
target_link_libraries(integration_explore PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json)
target_include_directories(integration_explore PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../launcher)
target_compile_definitions(integration_explore PRIVATE
  GLOCAL_LAUNCHER="$<TARGET_FILE:glocal>"
  GLOCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  GLOCAL_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(integration_explore glocal glocal_processes)
glocal_target_options(integration_explore)

glocal_gtest_case(integration_explore integration.explore.room
  ExploreRun.TheRoomIsExploredFinishedWithoutCollisionTheSameEveryRun 230 900)
