# Planning: the planner stand-in `route` (and, later, the exploration planner).
add_library(glocal_planning src/route_planner.cc)
target_include_directories(glocal_planning PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glocal_planning PUBLIC glocal_common)
glocal_target_options(glocal_planning)

add_subdirectory(node)
