#pragma once

// What a viewpoint is worth to the local planner: the number of distinct unknown voxels the
// lidar would see from it, at the best of the yaws tried (LidarGain computes it; tests may use
// any function of this signature).

#include <functional>

#include <Eigen/Core>

namespace glocal::planning {

struct ViewpointGain {
  double voxels = 0.0;  // distinct unknown voxels seen (a count; double for value arithmetic)
  double yaw = 0.0;     // the yaw (rad, about +z in O) that sees them
};

// The gain of a viewpoint at p_O; yaw_hint is where the robot looks now (yaws are tried from it).
// It must be safe to call from several threads at once (LocalPlanner::UpdateGains does).
using GainFunction = std::function<ViewpointGain(const Eigen::Vector3d& p_O, double yaw_hint)>;

}  // namespace glocal::planning
