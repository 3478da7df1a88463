#pragma once

// A finished submap as the sliding window emits it and the global map keeps it: frozen, in its
// own gravity-aligned frame M (paper §"Sliding Window": the window is cut every few seconds).

#include <cstdint>
#include <vector>

#include "glocal/common/time.h"
#include "glocal/common/transform.h"
#include "glocal/voxel/voxels.h"

namespace glocal::voxel {

// T_O_M is the odometry frame translated by a whole number of blocks to the block containing the
// middle scan's sensor position (yaw 0), so the TSDF is the window's, blocks renumbered, never
// resampled.
struct Submap {
  uint32_t id = 0;
  SimTime start;  // oldest scan
  SimTime end;    // newest scan
  Pose4Dof T_O_M;
  std::vector<SimTime> scan_stamps;
  std::vector<Transform> T_O_S;  // odometry poses of the sensor at the scans, oldest first
  TsdfLayer tsdf;                // in M
};

}  // namespace glocal::voxel
