# Global-map benchmarks: every bench_*.cc here is one Google Benchmark executable over submaps
# of a recorded maze route flight. Run: build/tests/bench/submaps/bench_<name>
# --benchmark_repetitions=3 (quote the medians).
find_package(Ceres 2.1 REQUIRED)
file(GLOB bench_submaps_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cc)
foreach(source ${bench_submaps_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source} ${CMAKE_SOURCE_DIR}/tests/unit/submaps/test_support.cc
    ${CMAKE_SOURCE_DIR}/tests/unit/sliding_window/test_support.cc)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests/unit/submaps)
  target_link_libraries(${name} PRIVATE benchmark::benchmark glocal_submaps glocal_sliding_window
    glocal_sensing glocal_common_io Ceres::ceres GTest::gtest)
  glocal_target_options(${name})
endforeach()

# The global map on a simulated route flight against the ground truth (an experiment, not a
# benchmark): see the header of flight_global_map.cc.
add_executable(flight_global_map flight_global_map.cc)
target_link_libraries(flight_global_map PRIVATE glocal_submaps glocal_sliding_window glocal_sensing
  glocal_app_framework glocal_common_io CLI11::CLI11 fmt::fmt)
target_compile_definitions(flight_global_map PRIVATE GLOCAL_PYTHON="${GLOCAL_PYTHON}")
glocal_target_options(flight_global_map)
