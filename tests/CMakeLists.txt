include(GoogleTest)

# Adds a test folder once it has a CMakeLists.txt (folders land one by one).
function(glocal_test_subdirectory dir)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endfunction()

glocal_test_subdirectory(unit)
glocal_test_subdirectory(integration)
glocal_test_subdirectory(system)
glocal_test_subdirectory(bench)
