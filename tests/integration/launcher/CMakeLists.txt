# The launcher end to end: crash, restart, Ctrl-C, bad configs, experiments, compose. Each
# ctest runs one gtest case on its own DDS domain (180..199 belong to lockstep/ and launcher/);
# the experiment's runs use the domains after its base (--jobs 2: 191, 192).
add_executable(integration_launcher launcher_test.cc)
target_link_libraries(integration_launcher PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json yaml-cpp)
target_include_directories(integration_launcher PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(integration_launcher PRIVATE
  GLOCAL_LAUNCHER="$<TARGET_FILE:glocal>"
  GLOCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  GLOCAL_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(integration_launcher glocal glocal_processes)
glocal_target_options(integration_launcher)

glocal_gtest_case(integration_launcher integration.launcher.sigkill_ends_run LauncherCrash.SigkilledStageEndsTheRunAndLeavesNoShm 183 600)
glocal_gtest_case(integration_launcher integration.launcher.sigkill_restart LauncherCrash.SigkilledStageIsRestartedAndTheRunSucceeds 184 600)
glocal_gtest_case(integration_launcher integration.launcher.sigint LauncherInterrupt.SigintStopsEveryComponentAndLeavesNoShm 185 600)
glocal_gtest_case(integration_launcher integration.launcher.bad_config LauncherBadConfig.* 186 300)
glocal_gtest_case(integration_launcher integration.launcher.compose LauncherCompose.* 187 300)
glocal_gtest_case(integration_launcher integration.launcher.experiment LauncherExperiment.* 190 1200)
# These three check that a run leaves nothing in /dev/shm; a process another test SIGKILLs
# meanwhile leaves Fast DDS port files there until its own launcher removes them, which they
# would count (seen once under ctest -j2). Every test that SIGKILLs a DDS process takes the lock.
set_tests_properties(integration.launcher.sigkill_ends_run integration.launcher.sigkill_restart
  integration.launcher.sigint PROPERTIES RESOURCE_LOCK dev_shm)
