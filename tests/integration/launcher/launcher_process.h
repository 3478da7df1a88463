#pragma once

// Helpers for the tests that drive the `glocal` launcher as a child process: start it, wait
// for it with deadlines (never assert on wall-clock time), find its children through /proc,
// and audit /dev/shm for what the run's processes left behind.

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

extern char** environ;

namespace glocal_test {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

inline std::string Launcher() { return GLOCAL_LAUNCHER; }
inline fs::path SourceDir() { return GLOCAL_SOURCE_DIR; }
inline std::string Mission(const std::string& name) {
  return (SourceDir() / "config" / "missions" / (name + ".yaml")).string();
}
inline std::string World(const std::string& name) {
  return (SourceDir() / "config" / "worlds" / (name + ".yaml")).string();
}

inline std::string ReadFile(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline bool FileContains(const fs::path& file, const std::string& needle) {
  return ReadFile(file).find(needle) != std::string::npos;
}

// null when missing or unparsable.
inline nlohmann::json ReadJson(const fs::path& file) {
  std::ifstream in(file);
  if (!in) return nullptr;
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    return nullptr;
  }
}

// Polls `done` until it holds or `timeout` passes.
inline bool WaitUntil(const std::function<bool()>& done, std::chrono::milliseconds timeout,
                      std::chrono::milliseconds poll = 100ms) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (done()) return true;
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(poll);
  }
}

// A fresh folder per test under the build tree; removed when the test passed, kept otherwise.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    const fs::path base = fs::path(GLOCAL_TEST_TMP_DIR);
    fs::create_directories(base);
    std::string pattern = (base / (tag + "-XXXXXX")).string();
    std::vector<char> buffer(pattern.begin(), pattern.end());
    buffer.push_back('\0');
    if (mkdtemp(buffer.data()) == nullptr) {
      ADD_FAILURE() << "mkdtemp " << pattern << ": " << std::strerror(errno);
    }
    path_ = buffer.data();
  }
  ~TempDir() {
    if (!::testing::Test::HasFailure()) {
      std::error_code ec;
      fs::remove_all(path_, ec);
    } else {
      std::cerr << "kept " << path_.string() << " for inspection\n";
    }
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// ----------------------------------------------------------------------------------------
// /proc

inline std::string Cmdline(pid_t pid) {
  std::string s = ReadFile("/proc/" + std::to_string(pid) + "/cmdline");
  for (char& c : s) {
    if (c == '\0') c = ' ';
  }
  return s;
}

inline std::optional<pid_t> ParentOf(pid_t pid) {
  const std::string stat = ReadFile("/proc/" + std::to_string(pid) + "/stat");
  const auto close = stat.rfind(')');  // comm may hold spaces and parentheses
  if (close == std::string::npos) return std::nullopt;
  std::istringstream rest(stat.substr(close + 1));
  char state = 0;
  pid_t ppid = 0;
  if (!(rest >> state >> ppid)) return std::nullopt;
  return ppid;
}

inline std::vector<pid_t> Pids() {
  std::vector<pid_t> pids;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/proc", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    pids.push_back(static_cast<pid_t>(std::stol(name)));
  }
  return pids;
}

inline std::vector<pid_t> ChildrenOf(pid_t parent) {
  std::vector<pid_t> children;
  for (pid_t pid : Pids()) {
    if (ParentOf(pid) == parent) children.push_back(pid);
  }
  return children;
}

// The child of `parent` whose executable is named `exe` (argv[0]'s file name).
inline std::optional<pid_t> ChildNamed(pid_t parent, const std::string& exe) {
  for (pid_t pid : ChildrenOf(parent)) {
    std::string cmd = ReadFile("/proc/" + std::to_string(pid) + "/cmdline");
    const std::string argv0 = cmd.substr(0, cmd.find('\0'));
    if (fs::path(argv0).filename() == exe) return pid;
  }
  return std::nullopt;
}

// Live processes whose command line contains every needle.
inline std::vector<pid_t> ProcessesMatching(const std::vector<std::string>& needles) {
  std::vector<pid_t> found;
  for (pid_t pid : Pids()) {
    if (pid == getpid()) continue;
    const std::string cmd = Cmdline(pid);
    bool all = !cmd.empty();
    for (const auto& n : needles) all = all && cmd.find(n) != std::string::npos;
    // A zombie has an empty cmdline; it is gone as far as resources go.
    if (all) found.push_back(pid);
  }
  return found;
}

// ----------------------------------------------------------------------------------------
// Child processes

struct Child {
  pid_t pid = -1;
  fs::path out;
  fs::path err;
};

// Starts argv in `cwd` (the source tree by default) with stdout/stderr to files in `dir`.
inline Child Start(const std::vector<std::string>& argv, const fs::path& dir,
                   const std::string& name, const fs::path& cwd = SourceDir()) {
  Child c;
  c.out = dir / (name + ".stdout");
  c.err = dir / (name + ".stderr");
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, c.out.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, c.err.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addchdir_np(&actions, cwd.c_str());
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const int rc = posix_spawn(&c.pid, argv[0].c_str(), &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    ADD_FAILURE() << "cannot start " << argv[0] << ": " << std::strerror(rc);
    c.pid = -1;
  }
  return c;
}

// The raw wait status, or nullopt on timeout.
inline std::optional<int> WaitExit(pid_t pid, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    int status = 0;
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return status;
    if (r < 0) return std::nullopt;
    if (std::chrono::steady_clock::now() > deadline) return std::nullopt;
    std::this_thread::sleep_for(20ms);
  }
}

// Whether the child has ended, without reaping it.
inline bool Exited(pid_t pid) {
  siginfo_t info{};
  if (waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOHANG | WNOWAIT) != 0) return true;
  return info.si_pid != 0;
}

// Exit code, or 128 + signal for a killed process.
inline int ExitCode(int status) {
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// Stops a launcher the test lost control of (a failed assertion, a timeout): SIGINT first so
// it stops its children in order, then SIGKILL for it and its children.
inline void StopLauncher(pid_t pid) {
  if (pid <= 0) return;
  int status = 0;
  if (waitpid(pid, &status, WNOHANG) != 0) return;  // already reaped (or not ours)
  kill(pid, SIGINT);
  if (WaitExit(pid, 30s)) return;
  const auto children = ChildrenOf(pid);
  kill(pid, SIGKILL);
  for (pid_t c : children) kill(c, SIGKILL);
  WaitExit(pid, 10s);
}

struct LauncherGuard {
  pid_t pid = -1;
  ~LauncherGuard() { StopLauncher(pid); }
};

struct Finished {
  int exit_code = -1;  // -1: did not finish in time (it was stopped)
  std::string out;
  std::string err;
};

// Runs the launcher with `args` to completion.
inline Finished RunLauncher(const std::vector<std::string>& args, const fs::path& dir,
                            const std::string& name, std::chrono::milliseconds timeout = 600s) {
  std::vector<std::string> argv{Launcher()};
  argv.insert(argv.end(), args.begin(), args.end());
  Child c = Start(argv, dir, name);
  Finished f;
  if (c.pid <= 0) return f;
  if (auto status = WaitExit(c.pid, timeout)) {
    f.exit_code = ExitCode(*status);
  } else {
    ADD_FAILURE() << name << ": launcher did not finish within " << timeout.count() << " ms";
    StopLauncher(c.pid);
  }
  f.out = ReadFile(c.out);
  f.err = ReadFile(c.err);
  return f;
}

// ----------------------------------------------------------------------------------------
// /dev/shm audit

inline const fs::path kShm = "/dev/shm";

inline std::set<std::string> ShmNames() {
  std::set<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(kShm, ec)) names.insert(e.path().filename().string());
  return names;
}

// fast_datasharing_<12 dot-separated hex bytes of the GUID prefix>_<entity>: bytes 4 and 5
// are the low 16 bits of the creating process id, little endian.
inline std::optional<int> DataSharingPidBits(const std::string& name) {
  const std::string prefix = "fast_datasharing_";
  if (name.rfind(prefix, 0) != 0 || name.size() < prefix.size() + 35) return std::nullopt;
  const std::string guid = name.substr(prefix.size(), 35);
  try {
    const int lo = std::stoi(guid.substr(4 * 3, 2), nullptr, 16);
    const int hi = std::stoi(guid.substr(5 * 3, 2), nullptr, 16);
    return lo | (hi << 8);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// Files under /dev/shm some live process maps, and inodes some live process holds a lock on.
inline std::set<std::string> MappedShmNames() {
  std::set<std::string> mapped;
  for (pid_t pid : Pids()) {
    std::ifstream maps("/proc/" + std::to_string(pid) + "/maps");
    std::string line;
    while (std::getline(maps, line)) {
      const auto at = line.find("/dev/shm/");
      if (at == std::string::npos) continue;
      std::string file = line.substr(at + 9);
      if (const auto d = file.find(" (deleted)"); d != std::string::npos) file.resize(d);
      mapped.insert(file);
    }
  }
  return mapped;
}

inline std::set<unsigned long> LockedInodes() {
  std::set<unsigned long> inodes;
  std::ifstream locks("/proc/locks");
  std::string line;
  while (std::getline(locks, line)) {
    // "1: FLOCK  ADVISORY  WRITE 22218 00:1b:2087 0 EOF" (or with "->" for blocked waiters)
    std::istringstream s(line);
    std::string field;
    std::vector<std::string> fields;
    while (s >> field) fields.push_back(field);
    for (const auto& f : fields) {
      const auto second = f.rfind(':');
      if (std::count(f.begin(), f.end(), ':') == 2 && second + 1 < f.size()) {
        try {
          inodes.insert(std::stoul(f.substr(second + 1)));
        } catch (const std::exception&) {
        }
      }
    }
  }
  return inodes;
}

// One look at /dev/shm: the given processes' data-sharing pools (pid bits in the GUID), and
// Fast DDS transport segments/ports that appeared since `before` and that no live process
// maps or locks. A segment counts as held while its "_el" lock file is locked: its owner
// creates that file before the segment (the lock file's inode is the older one) and holds its
// lock while the segment lives, so a concurrent test's process whose segment exists but is
// not mapped yet is not counted.
inline std::set<std::string> ShmUnownedSince(const std::set<std::string>& before,
                                             const std::vector<pid_t>& pids) {
  std::set<std::string> left;
  const std::set<std::string> names = ShmNames();
  const std::set<std::string> mapped = MappedShmNames();
  const std::set<unsigned long> locked = LockedInodes();
  const auto is_locked = [&](const std::string& name) {
    struct stat st {};
    return stat((kShm / name).c_str(), &st) == 0 &&
           locked.contains(static_cast<unsigned long>(st.st_ino));
  };
  for (const auto& name : names) {
    if (before.contains(name)) continue;
    if (const auto bits = DataSharingPidBits(name)) {
      for (pid_t pid : pids) {
        if ((pid & 0xffff) == *bits) {
          left.insert(name);
          break;
        }
      }
      continue;
    }
    if (name.rfind("fastrtps_", 0) != 0) continue;
    if (mapped.contains(name) || is_locked(name)) continue;
    if (names.contains(name + "_el") && is_locked(name + "_el")) continue;
    // A lock file whose segment is still mapped belongs to a live process.
    if (name.size() > 3 && name.ends_with("_el") &&
        mapped.contains(name.substr(0, name.size() - 3)))
      continue;
    left.insert(name);
  }
  return left;
}

// What the given processes left in /dev/shm. Files that existed before the test never count:
// they are someone else's. Tests run in parallel, so a file another test's process is
// creating or removing can look unowned for an instant (and `fastdds shm clean`, run by a
// launcher after a crash, may delete a starting process's lock file before it takes the
// lock). A leftover stays: only what looks unowned in every look over two seconds counts.
inline std::vector<std::string> ShmLeftovers(const std::set<std::string>& before,
                                             const std::vector<pid_t>& pids) {
  std::set<std::string> left = ShmUnownedSince(before, pids);
  for (int look = 0; look < 10 && !left.empty(); ++look) {
    std::this_thread::sleep_for(200ms);
    const std::set<std::string> again = ShmUnownedSince(before, pids);
    std::erase_if(left, [&](const std::string& name) { return !again.contains(name); });
  }
  return {left.begin(), left.end()};
}

// Expects every needle in text (error messages name what was wrong).
inline void ExpectMentions(const std::string& text, const std::vector<std::string>& needles) {
  for (const auto& n : needles) {
    EXPECT_NE(text.find(n), std::string::npos) << "no '" << n << "' in:\n" << text;
  }
}

inline std::string Join(const std::vector<std::string>& v, const std::string& sep = "\n  ") {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

}  // namespace glocal_test
