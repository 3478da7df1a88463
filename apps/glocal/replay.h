#pragma once

// `glocal replay-frontiers RUN_DIR`: the frontier service rebuilt from what a run persisted (its
// effective config, its submaps and the newest pose graph), to see offline what the global
// planner saw: the frontier set, why each frontier is or is not reachable, and the answer to a
// path request from a given point. For a finished run that is its last state; a live run's
// folder can be read too (only files whose write completed are read). The sliding window is not
// persisted, so frontiers it had seen but no submap holds yet are listed as open.

#include <filesystem>
#include <optional>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "glocal/common/result.h"

namespace glocal::launcher {

struct ReplayRequest {
  std::filesystem::path run_dir;
  // Where the request starts, in O; default: the run's last odometry estimate (trajectory.csv).
  std::optional<Eigen::Vector3d> from_O = std::nullopt;
};

// The report (see the command's help); fails naming the file that is missing or unreadable.
Result<nlohmann::json> ReplayFrontiers(const ReplayRequest& request);

}  // namespace glocal::launcher
