add_subdirectory(framework)

# One process per component: each main() is the shared skeleton.
foreach(component relay_source relay_stage relay_sink)
  add_executable(glocal_${component} components/${component}_main.cc)
  target_link_libraries(glocal_${component} PRIVATE glocal_app_framework)
  glocal_target_options(glocal_${component})
endforeach()
