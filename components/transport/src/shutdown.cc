#include "glocal/transport/shutdown.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <fstream>
#include <optional>
#include <set>
#include <csignal>
#include <cstdlib>
#include <mutex>
#include <thread>

#include <pthread.h>

namespace glocal::transport {

namespace {
std::atomic<int> g_signal{0};
}

std::stop_source& StopOnSignals() {
  static std::stop_source source;
  static std::once_flag once;
  std::call_once(once, [] {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    std::thread([set] {
      for (;;) {
        int signal = 0;
        if (sigwait(&set, &signal) != 0) continue;
        g_signal.store(signal);
        source.request_stop();
      }
    }).detach();
  });
  return source;
}

int StopSignal() { return g_signal.load(); }

}  // namespace glocal::transport

namespace glocal::transport {

namespace {

// fast_datasharing_<guid prefix>_<entity id>: the GUID prefix is 12 dot-separated hex bytes;
// bytes 4 and 5 hold the creating process id (little endian, low 16 bits).
std::optional<int> PidBitsOf(const std::string& name) {
  constexpr std::string_view kPrefix = "fast_datasharing_";
  if (!name.starts_with(kPrefix)) return std::nullopt;
  const std::string guid = name.substr(kPrefix.size(), 35);  // "01.0f.78.fd.36.22.eb.fe.00.00.00.00"
  if (guid.size() != 35) return std::nullopt;
  const auto byte = [&](size_t i) { return std::stoi(guid.substr(i * 3, 2), nullptr, 16); };
  try {
    return byte(4) | (byte(5) << 8);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// Every file under /dev/shm that some live process has mapped.
std::set<std::string> MappedShmFiles() {
  std::set<std::string> mapped;
  for (const auto& proc : std::filesystem::directory_iterator("/proc")) {
    const std::string pid = proc.path().filename().string();
    if (pid.empty() || !std::isdigit(static_cast<unsigned char>(pid[0]))) continue;
    std::ifstream maps(proc.path() / "maps");
    std::string line;
    while (std::getline(maps, line)) {
      const auto at = line.find("/dev/shm/");
      if (at == std::string::npos) continue;
      std::string file = line.substr(at + 9);
      if (const auto deleted = file.find(" (deleted)"); deleted != std::string::npos) file.resize(deleted);
      mapped.insert(file);
    }
  }
  return mapped;
}

}  // namespace

std::vector<std::filesystem::path> DataSharingFilesOf(const std::vector<int>& pids,
                                                      const std::filesystem::path& shm_dir) {
  std::vector<std::filesystem::path> files;
  if (!std::filesystem::is_directory(shm_dir)) return files;
  for (const auto& entry : std::filesystem::directory_iterator(shm_dir)) {
    const std::string name = entry.path().filename().string();
    const auto bits = PidBitsOf(name);
    if (!bits) continue;
    for (int pid : pids) {
      if ((pid & 0xffff) == *bits) files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<std::filesystem::path> CleanShmLeftovers(const std::vector<int>& dead_pids) {
  std::vector<std::filesystem::path> removed;
  // The GUID holds only 16 bits of the pid, so a live process could share them: a file that
  // any live process still maps is never removed.
  const std::set<std::string> mapped = MappedShmFiles();
  for (const auto& file : DataSharingFilesOf(dead_pids)) {
    if (mapped.contains(file.filename().string())) continue;
    std::error_code ec;
    if (std::filesystem::remove(file, ec)) removed.push_back(file);
  }
  // Transport segments and ports carry lock files; Fast DDS's own tool removes the unlocked ones.
  [[maybe_unused]] const int rc = std::system("fastdds shm clean > /dev/null 2>&1");
  return removed;
}

}  // namespace glocal::transport
