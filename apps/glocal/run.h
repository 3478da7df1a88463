#pragma once

#include <filesystem>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "glocal/app/mission.h"

namespace glocal::launcher {

struct RunRequest {
  std::filesystem::path mission_file;
  app::MissionOverrides overrides;
  std::filesystem::path out;                 // run folder; empty: runs/<mission>-<time>-seed<N>
  bool single_process = false;               // every component as a thread of this process
  std::optional<double> realtime_factor;     // set: realtime clock at this factor
  bool dry_run = false;                      // print the commands, start nothing
  bool show_progress = true;
  std::vector<std::string> command_line;     // recorded in summary.json
};

struct RunOutcome {
  int exit_code = 0;
  std::filesystem::path run_dir;
  nlohmann::json summary;
};

// The command that starts one component's process. The launcher and docker/compose.yaml both
// use it, so what the launcher tests is what compose starts.
std::vector<std::string> ComponentCommand(const std::string& executable_dir,
                                          const std::string& component,
                                          const std::string& config_file,
                                          const std::string& run_dir);

// Starts the mission's graph, supervises it and writes the run folder: config.yaml (the
// effective config), logs/<component>.log, components/<component>.json, summary.json.
RunOutcome RunMission(const RunRequest& request, std::stop_token stop);

}  // namespace glocal::launcher
