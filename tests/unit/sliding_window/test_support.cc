#include "test_support.h"

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <string>
#include <utility>

#include "glocal/world/world.h"

namespace glocal::sliding_window::test {

namespace {

// Scans are every 0.1 s; the controller is re-evaluated at half that so a waypoint switch
// never waits a whole scan.
constexpr double kControlStepS = 0.05;
constexpr double kWaypointReachedM = 0.2;

world::MeshIndex RoomIndex() {
  world::WorldConfig config;
  config.generator.type = "room";
  auto world = world::BuildWorld(config);
  if (!world.ok()) {
    std::cerr << "room world: " << world.reason() << std::endl;
    std::abort();
  }
  auto index = world::MeshIndex::Create(world->mesh);
  if (!index.ok()) {
    std::cerr << "room mesh index: " << index.reason() << std::endl;
    std::abort();
  }
  return std::move(index).value();
}

}  // namespace

void FlyMazeRoute(double duration_s,
                  const std::function<void(const sensing::ScanSample&)>& on_scan) {
  sensing::SensingConfig config;
  config.world.generator.type = "maze";  // default seed; the default drift level is none
  auto created = sensing::Simulator::Create(config, /*seed=*/1);
  ASSERT_TRUE(created.ok()) << created.reason();
  sensing::Simulator& sim = **created;
  const std::vector<Vector3> route = sim.RouteO();
  ASSERT_GE(route.size(), 2u);

  size_t waypoint = 0;
  bool route_ended = false;
  const auto next_leg = [&] {
    if (++waypoint == route.size()) {
      route_ended = true;
      return;
    }
    const Vector3 leg = route[waypoint] - sim.odometry_pose_O().position();
    sim.SetCommand(Pose4Dof(route[waypoint], std::atan2(leg.y(), leg.x())), 1.0, false);
  };
  next_leg();  // route[0] is the start

  const SimTime end = SimTime::FromSeconds(duration_s);
  const SimTime step = SimTime::FromSeconds(kControlStepS);
  sensing::SimulatorOutput out;
  SimTime now = SimTime::Zero();
  sim.AdvanceTo(now, out);  // the scan at t = 0
  while (true) {
    for (const sensing::ScanSample& scan : out.scans) {
      if (scan.stamp <= end) on_scan(scan);
    }
    out.clear();
    if (now >= end) break;
    if ((route[waypoint] - sim.odometry_pose_O().position()).norm() < kWaypointReachedM) {
      next_leg();
      ASSERT_FALSE(route_ended) << "the maze route ended at " << now.seconds() << " s";
    }
    now += step;
    sim.AdvanceTo(now, out);
  }
  ASSERT_EQ(sim.collisions(), 0u) << "the route flight collided";
}

std::vector<RecordedScan> RecordMazeRoute(double duration_s, size_t every) {
  std::vector<RecordedScan> scans;
  size_t seen = 0;
  FlyMazeRoute(duration_s, [&](const sensing::ScanSample& s) {
    if (seen++ % every == 0) scans.push_back({s.stamp, s.T_O_S, s.points_S});
  });
  return scans;
}

RoomScanner::RoomScanner()
    : lidar_(sensing::LidarConfig{}), index_(RoomIndex()), rng_(1, "test/room_scanner") {}

Transform RoomScanner::SensorPose(const Vector3& body_position, double yaw_rad) const {
  return Pose4Dof(body_position, yaw_rad).ToTransform() * lidar_.T_B_S();
}

std::vector<Eigen::Vector3f> RoomScanner::Scan(const Transform& T_W_S) {
  std::vector<Eigen::Vector3f> points;
  lidar_.Capture(index_, T_W_S, rng_, points);
  return points;
}

SlidingWindowConfig WindowConfig(const std::string& policy) {
  SlidingWindowConfig config;
  config.expiry.policy = policy;
  return config;
}

::testing::AssertionResult SameTsdf(const voxel::TsdfLayer& a_layer,
                                    const voxel::TsdfLayer& b_layer,
                                    const voxel::BlockIndex& shift) {
  if (a_layer.num_blocks() != b_layer.num_blocks()) {
    return ::testing::AssertionFailure()
           << a_layer.num_blocks() << " blocks vs " << b_layer.num_blocks();
  }
  for (const voxel::BlockIndex& index : b_layer.SortedBlocks()) {
    const voxel::TsdfBlock& b = *b_layer.Find(index);
    const voxel::TsdfBlock* a = a_layer.Find(index + shift);
    if (a == nullptr) {
      return ::testing::AssertionFailure()
             << "block (" << (index + shift).transpose() << ") is missing";
    }
    if (a->used != b.used) {
      return ::testing::AssertionFailure()
             << "block (" << index.transpose() << "): used " << a->used << " vs " << b.used;
    }
    for (size_t i = 0; i < b.size(); ++i) {
      const voxel::TsdfVoxel& va = a->voxels()[i];
      const voxel::TsdfVoxel& vb = b.voxels()[i];
      if (!(va == vb)) {
        return ::testing::AssertionFailure()
               << "block (" << index.transpose() << ") voxel " << i << ": (" << va.weighted_distance
               << ", " << va.weight << ", " << va.observations << ") vs (" << vb.weighted_distance
               << ", " << vb.weight << ", " << vb.observations << ")";
      }
    }
  }
  return ::testing::AssertionSuccess();
}

}  // namespace glocal::sliding_window::test
