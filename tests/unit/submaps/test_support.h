#pragma once

// Test support for the global map: finished submaps of a known world. The maze route is flown
// without drift, so every odometry pose is the truth; tests inject their own pose errors.

#include <cstdint>
#include <vector>

#include "glocal/common/transform.h"
#include "glocal/submaps/submap_data.h"

namespace glocal::submaps::test {

// Submaps of the first duration_s of the maze route flight (sliding window with the default
// 10 s time expiry, cut every 6 s), processed with the default config, in id order. Computed
// once per duration per test process.
const std::vector<ProcessedSubmap>& MazeSubmaps(double duration_s = 60.0);

// The true submap poses T_O_M of MazeSubmaps (== their odometry poses: no drift).
std::vector<Pose4Dof> TruePoses(const std::vector<ProcessedSubmap>& submaps);

// Drift-like pose errors: consecutive submaps' relative poses get independent Gaussian errors
// (sigma per axis and yaw), accumulated along the sequence from the first submap, which stays
// exact. The same seed gives the same poses.
std::vector<Pose4Dof> DriftedPoses(const std::vector<Pose4Dof>& truth, double sigma_xy_m,
                                   double sigma_z_m, double sigma_yaw_rad, uint64_t seed);

// Position and yaw error of `estimate` against `truth`, after expressing both relative to
// their first pose (the pose graph fixes the first submap).
struct PoseErrors {
  double rms_position_m = 0.0;
  double max_position_m = 0.0;
  double rms_yaw_rad = 0.0;
};
PoseErrors Compare(const std::vector<Pose4Dof>& estimate, const std::vector<Pose4Dof>& truth);

}  // namespace glocal::submaps::test
