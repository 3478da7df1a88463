# Lockstep determinism end to end: the relay chain's sink hash does not depend on the process
# layout, repeats for a seed and differs between seeds; realtime runs complete. Each ctest runs
# one gtest case on its own DDS domain.
add_executable(integration_lockstep lockstep_test.cc)
target_link_libraries(integration_lockstep PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json)
target_include_directories(integration_lockstep PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../launcher)
target_compile_definitions(integration_lockstep PRIVATE
  GLOCAL_LAUNCHER="$<TARGET_FILE:glocal>"
  GLOCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  GLOCAL_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(integration_lockstep glocal glocal_processes)
glocal_target_options(integration_lockstep)

glocal_gtest_case(integration_lockstep integration.lockstep.layout_independent Lockstep.SameHashInProcessesAndInOneProcess 180 1200)
glocal_gtest_case(integration_lockstep integration.lockstep.repeatable Lockstep.SameSeedTwiceGivesTheSameHash 181 900)
glocal_gtest_case(integration_lockstep integration.lockstep.realtime Lockstep.RealtimeRunCompletes 182 600)
