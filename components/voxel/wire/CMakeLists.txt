# Voxel layers on the wire (glocal_msgs/mapping.idl): block batches, the producer's batch stream
# the consumer's mirror, and the assembler of finished submaps. Used by every node that publishes
# or mirrors a map.
add_library(glocal_voxel_wire src/block_wire.cc src/map_mirror.cc src/submap_assembler.cc
  src/submap_receiver.cc)
target_include_directories(glocal_voxel_wire PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glocal_voxel_wire PUBLIC glocal_voxel glocal_transport)
glocal_target_options(glocal_voxel_wire)
