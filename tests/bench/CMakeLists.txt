# Benchmarks (DESIGN.md §7): Google Benchmark executables, reported side by side with a peer.

# Benchmark payloads: 0.1 / 1 / 4 MB plain block batches (idl/bench/bench.idl).
glocal_idl_library(glocal_bench_msgs OUTPUT_SUBDIR glocal_bench IDL_ROOT ${CMAKE_SOURCE_DIR}/idl
  FILES ${CMAKE_SOURCE_DIR}/idl/bench/bench.idl)

# Transport latency and throughput: zero-copy data-sharing vs copying SHM vs UDP loopback.
# Run: GLOCAL_DDS_DOMAIN=<free domain> build/tests/bench/bench_transport
add_executable(bench_transport bench_transport.cc)
target_link_libraries(bench_transport PRIVATE benchmark::benchmark glocal_transport glocal_bench_msgs)
target_compile_definitions(bench_transport PRIVATE
  GLOCAL_BENCH_QOS_FILE="${CMAKE_SOURCE_DIR}/config/qos/bench.xml")
glocal_target_options(bench_transport)

# Lidar ray casting per scan: Embree packets vs single rays, box room and generated maze.
# Run: build/tests/bench/bench_lidar --benchmark_repetitions=5 (quote the median)
add_executable(bench_lidar bench_lidar.cc)
target_link_libraries(bench_lidar PRIVATE benchmark::benchmark glocal_sensing)
glocal_target_options(bench_lidar)

# The drift levels' calibration tool (config/drift/README.md): Monte Carlo of the drift model
# along a recorded trajectory. Run: build/tests/bench/drift_monte_carlo TRAJECTORY_CSV
add_executable(drift_monte_carlo drift_monte_carlo.cc)
target_link_libraries(drift_monte_carlo PRIVATE glocal_sensing glocal_common_io)
target_compile_definitions(drift_monte_carlo PRIVATE GLOCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
glocal_target_options(drift_monte_carlo)

# Mapping per scan on recorded maze scans: our projective TSDF integrator (sliding-window
# integrate + deintegrate, integrate only) beside OctoMap's OcTree::insertPointCloud, and the
# window's batch ESDF. Run: build/tests/bench/bench_mapping --benchmark_repetitions=3 (quote the
# medians; a ratio summary follows the table)
find_package(octomap 1.9 REQUIRED CONFIG)  # Debian: /usr/share/octomap/octomap-config.cmake
add_executable(bench_mapping bench_mapping.cc)
target_link_libraries(bench_mapping PRIVATE
  benchmark::benchmark glocal_voxel glocal_sensing octomap)
glocal_target_options(bench_mapping)
add_subdirectory(submaps)
add_subdirectory(frontiers)
