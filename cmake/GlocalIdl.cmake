# Generates C++ wire types from IDL with fastddsgen at build time (never committed).
#   glocal_idl_library(<target> OUTPUT_SUBDIR <dir> IDL_ROOT <root> FILES <idl>...)
# Headers land in ${CMAKE_BINARY_DIR}/idl_gen/<dir>/ and are included as "<dir>/<name>.h";
# keep <dir> equal to the IDL folder name so includes between IDL folders resolve too.
find_program(FASTDDSGEN fastddsgen REQUIRED)

function(glocal_idl_library target)
  cmake_parse_arguments(ARG "" "OUTPUT_SUBDIR;IDL_ROOT" "FILES" ${ARGN})
  set(out_dir ${CMAKE_BINARY_DIR}/idl_gen/${ARG_OUTPUT_SUBDIR})
  file(MAKE_DIRECTORY ${out_dir})
  set(sources)
  set(generated)
  foreach(idl IN LISTS ARG_FILES)
    get_filename_component(name ${idl} NAME_WE)
    list(APPEND generated ${out_dir}/${name}.cxx ${out_dir}/${name}.h
                          ${out_dir}/${name}PubSubTypes.cxx ${out_dir}/${name}PubSubTypes.h)
    list(APPEND sources ${out_dir}/${name}.cxx ${out_dir}/${name}PubSubTypes.cxx)
  endforeach()
  file(GLOB_RECURSE all_idl CONFIGURE_DEPENDS ${ARG_IDL_ROOT}/*.idl)
  # One fastddsgen call per library: it also (re)writes the files of every included IDL, so
  # separate calls would race on them in a parallel build.
  add_custom_command(
    OUTPUT ${generated}
    COMMAND ${FASTDDSGEN} -replace -I ${ARG_IDL_ROOT} -d ${out_dir} ${ARG_FILES}
    DEPENDS ${ARG_FILES} ${all_idl}
    COMMENT "fastddsgen ${ARG_OUTPUT_SUBDIR}"
    VERBATIM)
  add_library(${target} STATIC ${sources})
  target_include_directories(${target} SYSTEM PUBLIC ${CMAKE_BINARY_DIR}/idl_gen)
  target_link_libraries(${target} PUBLIC fastcdr fastrtps)
  target_compile_features(${target} PUBLIC cxx_std_20)
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
