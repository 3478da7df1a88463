# The sliding window through the launcher, mirrored by this test process over zero-copy
# data-sharing. Domains 210..214 belong to window/.
add_executable(integration_window window_test.cc)
target_link_libraries(integration_window PRIVATE glocal_sliding_window_node GTest::gtest_main
  nlohmann_json::nlohmann_json)
target_include_directories(integration_window PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../launcher)
target_compile_definitions(integration_window PRIVATE
  GLOCAL_LAUNCHER="$<TARGET_FILE:glocal>"
  GLOCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  GLOCAL_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(integration_window glocal glocal_processes)
glocal_target_options(integration_window)

glocal_gtest_case(integration_window integration.window.mirror
  WindowRun.ALateJoiningMirrorEqualsTheWindowByZeroCopy 210 600)
glocal_gtest_case(integration_window integration.window.route
  WindowRun.RoomRouteFlightKeepsTheWindowBoundedAndCutsSubmaps 211 600)
