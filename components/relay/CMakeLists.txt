# Diagnostic relay chain (source -> stage -> sink) that exercises the platform end to end.
add_library(glocal_relay src/relay.cc)
target_include_directories(glocal_relay PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glocal_relay PUBLIC glocal_common)
glocal_target_options(glocal_relay)

add_library(glocal_relay_node node/src/relay_nodes.cc)
target_include_directories(glocal_relay_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/node/include)
target_link_libraries(glocal_relay_node PUBLIC glocal_relay glocal_transport)
glocal_target_options(glocal_relay_node)
