#pragma once

#include <filesystem>
#include <stop_token>
#include <string>
#include <vector>

namespace glocal::transport {

// Blocks SIGINT and SIGTERM in the calling thread and starts a thread that turns them into a
// stop request. Call first thing in main(), before any other thread (Fast DDS's included)
// exists, so every thread inherits the mask and the signal is seen exactly once. Idempotent.
std::stop_source& StopOnSignals();
// The signal that requested the stop, or 0.
int StopSignal();

// Files in `shm_dir` that Fast DDS created for the given (dead) processes: data-sharing pools
// (fast_datasharing_<guid prefix>_<entity>, whose GUID prefix holds the process id) — which
// `fastdds shm clean` never removes — plus their lock files.
std::vector<std::filesystem::path> DataSharingFilesOf(const std::vector<int>& pids,
                                                      const std::filesystem::path& shm_dir = "/dev/shm");

// Removes what crashed processes left in /dev/shm: their data-sharing pools, then every
// shared-memory transport segment and port no live process holds (`fastdds shm clean`).
// Returns the removed data-sharing files; live processes' files are never touched.
std::vector<std::filesystem::path> CleanShmLeftovers(const std::vector<int>& dead_pids);

}  // namespace glocal::transport
