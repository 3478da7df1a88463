#include "plots.h"

#include <chrono>
#include <set>

#include <spdlog/spdlog.h>

#include "supervisor.h"

namespace glocal::launcher {

namespace {

// Installed: <prefix>/share/glocal/scripts; in the build tree: the evaluation's sources.
std::filesystem::path ScriptPath(const std::string& script) {
  const auto installed = ExecutableDir().parent_path() / "share" / "glocal" / "scripts" / script;
  if (std::filesystem::exists(installed)) return installed;
  return std::filesystem::path(GLOCAL_SOURCE_DIR) / "components" / "evaluation" / "scripts" /
         script;
}

}  // namespace

nlohmann::json DrawPlots(const std::string& script, const std::filesystem::path& dir) {
  const auto path = ScriptPath(script);
  if (!std::filesystem::exists(path))
    return {{"error", "plot script " + path.string() + " not found"}};
  const auto log = dir / "logs" / "plots.log";
  std::filesystem::create_directories(log.parent_path());
  auto pid = Spawn({GLOCAL_PYTHON, path.string(), dir.string()}, log);
  if (!pid.ok()) return {{"error", pid.reason()}};
  const auto status = WaitFor(*pid, std::chrono::minutes(5));
  if (!status || !status->ok()) {
    const std::string what = status ? status->Describe() : "did not finish within 5 min";
    spdlog::warn("plots: {} {} (log: {})", script, what, log.string());
    return {{"error", script + " " + what + " (log: " + log.string() + ")"}};
  }
  std::set<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == ".png") files.insert(entry.path().filename().string());
  }
  return {{"files", files}};
}

}  // namespace glocal::launcher
