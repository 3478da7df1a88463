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
