# The submaps and frontiers processes through the launcher: persistence and restart. Domains 215..219 belong to
# submaps/.
add_executable(integration_submaps submaps_test.cc)
target_link_libraries(integration_submaps PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json)
target_include_directories(integration_submaps PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../launcher)
target_compile_definitions(integration_submaps PRIVATE
  GLOCAL_LAUNCHER="$<TARGET_FILE:glocal>"
  GLOCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  GLOCAL_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(integration_submaps glocal glocal_processes)
glocal_target_options(integration_submaps)

glocal_gtest_case(integration_submaps integration.submaps.restart
  SubmapsRun.RestartAfterSigkillResumesWithTheSameSubmapsAndPoses 215 900)
glocal_gtest_case(integration_submaps integration.frontiers.restart
  FrontiersRun.RestartAfterSigkillRestoresThePersistedSubmapsAndEndsWithTheSameSet 216 900)
# They SIGKILL a component: see the dev_shm lock in launcher/.
set_tests_properties(integration.submaps.restart integration.frontiers.restart
  PROPERTIES RESOURCE_LOCK dev_shm)
