#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "glocal/common/result.h"

namespace glocal::launcher {

// How a child process ended.
struct ExitStatus {
  bool signaled = false;
  int code = 0;    // exit code when !signaled
  int signal = 0;  // terminating signal when signaled

  bool ok() const { return !signaled && code == 0; }
  // "exited with status 1", "killed by signal 9 (SIGKILL)".
  std::string Describe() const;
  static ExitStatus FromWait(int wait_status);
};

// A started child: its own process group, signal mask reset, stdout and stderr appended to `log`.
struct Child {
  std::string name;
  std::vector<std::string> argv;
  std::filesystem::path log;
  pid_t pid = -1;
};

Result<pid_t> Spawn(const std::vector<std::string>& argv, const std::filesystem::path& log);

// Reaps one exited child without blocking: (pid, status), or nullopt if none has exited.
std::optional<std::pair<pid_t, ExitStatus>> ReapAny();
// Waits up to `timeout` for `pid` to exit.
std::optional<ExitStatus> WaitFor(pid_t pid, std::chrono::milliseconds timeout);

// The folder holding this executable (where the component executables live beside it).
std::filesystem::path ExecutableDir();

}  // namespace glocal::launcher
