# Global frontier update time: Ours beside the Merged and Submap comparison methods, on the
# submaps of a maze route flight. Run: build/tests/bench/frontiers/bench_frontiers
# --benchmark_repetitions=3 (quote the medians and the summary).
add_executable(bench_frontiers bench_frontiers.cc)
target_link_libraries(bench_frontiers PRIVATE benchmark::benchmark glocal_frontiers
  glocal_sliding_window glocal_sensing)
glocal_target_options(bench_frontiers)
