#pragma once

// Test support for the sliding window: scans from the simulator (a flight along the maze's
// route) or cast directly in the room world, and exact comparisons of TSDF layers.

#include <cstddef>
#include <functional>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Core>

#include "glocal/common/random.h"
#include "glocal/common/time.h"
#include "glocal/common/transform.h"
#include "glocal/sensing/lidar.h"
#include "glocal/sensing/simulator.h"
#include "glocal/sliding_window/sliding_window.h"
#include "glocal/voxel/voxels.h"
#include "glocal/world/mesh_index.h"

namespace glocal::sliding_window::test {

struct RecordedScan {
  SimTime stamp;
  Transform T_O_S;
  std::vector<Eigen::Vector3f> points_S;
};

// Flies the maze's route (generator maze, default seed, drift none, simulator seed 1) waypoint
// by waypoint at 1 m/s, heading along each leg, and hands every 10 Hz scan from t = 0 to
// duration_s (inclusive) to on_scan as it is captured. Fails the test if the route ends early
// or the vehicle collides.
void FlyMazeRoute(double duration_s,
                  const std::function<void(const sensing::ScanSample&)>& on_scan);

// The same flight, recorded: every `every`-th scan, from the one at t = 0 on (a window that
// moves farther per scan, at the same cost).
std::vector<RecordedScan> RecordMazeRoute(double duration_s, size_t every = 1);

// Scans of the generated room (8 x 6 x 3 m around the origin, a pillar at x in [1, 2]) cast
// directly with the default lidar, no simulator clock: the caller chooses stamps and poses.
class RoomScanner {
 public:
  RoomScanner();
  // The sensor pose of the body at (x, y, z) with yaw, lidar mounted as configured.
  Transform SensorPose(const Vector3& body_position, double yaw_rad) const;
  std::vector<Eigen::Vector3f> Scan(const Transform& T_W_S);

 private:
  sensing::Lidar lidar_;
  world::MeshIndex index_;
  Rng rng_;
};

// A window config with the paper's map settings and the given policy.
SlidingWindowConfig WindowConfig(const std::string& policy);

// Both layers hold the same block set and identical voxels and used counts, where block b of
// `b_layer` corresponds to block b + shift of `a_layer`.
::testing::AssertionResult SameTsdf(const voxel::TsdfLayer& a_layer,
                                    const voxel::TsdfLayer& b_layer,
                                    const voxel::BlockIndex& shift = voxel::BlockIndex::Zero());

}  // namespace glocal::sliding_window::test
