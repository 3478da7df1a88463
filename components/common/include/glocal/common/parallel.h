#pragma once

// Parallel loops whose results cannot depend on the thread count or on scheduling: every index
// owns the data it writes, so which thread runs it does not matter. Threads are started per call
// and joined before it returns, so no idle worker spins between calls: on a robot's few cores it
// would take time from the other processes.

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <thread>
#include <vector>

namespace glocal {

// Runs f(i) for i in [0, n) on up to `threads` threads (the caller's among them).
template <class F>
void ParallelFor(int threads, size_t n, F&& f) {
  const int t = static_cast<int>(std::min<size_t>(std::max(threads, 1), n));
  if (t <= 1) {
    for (size_t i = 0; i < n; ++i) f(i);
    return;
  }
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i = next.fetch_add(1); i < n; i = next.fetch_add(1)) f(i);
  };
  std::vector<std::jthread> pool;
  pool.reserve(t - 1);
  for (int k = 1; k < t; ++k) pool.emplace_back(work);
  work();
}

}  // namespace glocal
