add_subdirectory(framework)

# One process per component: each main() is the shared skeleton. The executable is
# glocal_<component>; its target is process_<component> (the component's libraries own the
# glocal_<component> target names). `glocal_processes` builds them all.
set(GLOCAL_COMPONENTS relay_source relay_stage relay_sink sensing sliding_window submaps frontiers
  evaluation planning)
add_custom_target(glocal_processes)
foreach(component ${GLOCAL_COMPONENTS})
  add_executable(process_${component} components/${component}_main.cc)
  set_target_properties(process_${component} PROPERTIES OUTPUT_NAME glocal_${component})
  target_link_libraries(process_${component} PRIVATE glocal_app_framework)
  glocal_target_options(process_${component})
  add_dependencies(glocal_processes process_${component})
endforeach()

# The launcher: process supervision, run folders, experiments, compose generation, replays.
add_library(glocal_launcher glocal/supervisor.cc glocal/run.cc glocal/experiment.cc glocal/compose.cc
                           glocal/plots.cc glocal/replay.cc)
target_include_directories(glocal_launcher PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/glocal)
target_link_libraries(glocal_launcher PUBLIC glocal_app_framework)
# Plots need matplotlib: Debian's python3 has it (install_deps.sh), another python3 first in PATH
# may not.
find_program(GLOCAL_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT GLOCAL_PYTHON)
  find_program(GLOCAL_PYTHON python3 REQUIRED)
endif()
target_compile_definitions(glocal_launcher PRIVATE GLOCAL_SOURCE_DIR="${GLOCAL_SOURCE_DIR}"
                                                   GLOCAL_PYTHON="${GLOCAL_PYTHON}")
glocal_target_options(glocal_launcher)

add_executable(glocal glocal/main.cc)
target_link_libraries(glocal PRIVATE glocal_launcher)
glocal_target_options(glocal)

list(TRANSFORM GLOCAL_COMPONENTS PREPEND process_ OUTPUT_VARIABLE _component_targets)
install(TARGETS glocal ${_component_targets} RUNTIME DESTINATION bin)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/components/evaluation/scripts/ DESTINATION share/glocal/scripts)
