# Pure core: geometry, 4-DoF poses, time, Result, config declaration and validation.
add_library(glocal_common src/random.cc src/time.cc src/transform.cc)
target_include_directories(glocal_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glocal_common PUBLIC Eigen3::Eigen)
glocal_target_options(glocal_common)

# Strict YAML loading of config structs; used by apps and tests, never by cores.
add_library(glocal_common_io io/yaml_config.cc)
target_include_directories(glocal_common_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/io/include)
target_link_libraries(glocal_common_io PUBLIC glocal_common yaml-cpp)
glocal_target_options(glocal_common_io)
