add_subdirectory(framework)

# One process per component: each main() is the shared skeleton.
foreach(component relay_source relay_stage relay_sink)
  add_executable(glocal_${component} components/${component}_main.cc)
  target_link_libraries(glocal_${component} PRIVATE glocal_app_framework)
  glocal_target_options(glocal_${component})
endforeach()

# The launcher: process supervision, run folders, experiments, compose generation.
add_library(glocal_launcher glocal/supervisor.cc glocal/run.cc glocal/experiment.cc glocal/compose.cc)
target_include_directories(glocal_launcher PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/glocal)
target_link_libraries(glocal_launcher PUBLIC glocal_app_framework)
glocal_target_options(glocal_launcher)

add_executable(glocal glocal/main.cc)
target_link_libraries(glocal PRIVATE glocal_launcher)
glocal_target_options(glocal)

install(TARGETS glocal glocal_relay_source glocal_relay_stage glocal_relay_sink RUNTIME DESTINATION bin)
