# The process skeleton shared by every app: mission loading, component registry, run loop.
add_library(glocal_app_framework src/mission.cc src/component.cc src/registry.cc)
target_include_directories(glocal_app_framework PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glocal_app_framework PUBLIC glocal_common_io glocal_transport glocal_relay_node
                                                  glocal_sensing_node glocal_sliding_window_node
                                                  glocal_submaps_node glocal_frontiers_node glocal_planning_node
                                                  glocal_evaluation_node
                                                  CLI11::CLI11 spdlog::spdlog)
glocal_target_options(glocal_app_framework)
