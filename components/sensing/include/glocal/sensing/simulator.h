#pragma once

// The headless simulator: one world, one vehicle, its lidar, the odometry drift, collisions
// and simulated place recognition, advanced over sim time in fixed sub-steps. Everything that
// sees ground truth lives here (and in the evaluation); the outside gets the drifted odometry.
//
// Time: the vehicle is integrated at vehicle.rate_hz; scans are captured at every multiple of
// the lidar period (t = 0 included), as a snapshot at that instant. All times are integer
// nanoseconds, so the schedule does not depend on the tick period's rounding.

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "glocal/common/config.h"
#include "glocal/common/drift.h"
#include "glocal/common/random.h"
#include "glocal/common/time.h"
#include "glocal/sensing/drift.h"
#include "glocal/sensing/lidar.h"
#include "glocal/sensing/place_recognition.h"
#include "glocal/sensing/vehicle.h"
#include "glocal/world/mesh_index.h"
#include "glocal/world/world.h"

namespace glocal::sensing {

struct SensingConfig {
  world::WorldConfig world;  // usually the mission's `world:` file
  DriftConfig drift;         // usually the mission's drift level
  LidarConfig lidar;
  VehicleConfig vehicle;
  PlaceRecognitionConfig place_recognition;
  bool end_run_on_collision = true;

  template <class V>
  void VisitFields(V& v) {
    v("world", world, "the world (set by the mission's world file)");
    v("drift", drift, "odometry drift (set by the mission's drift level)");
    v("lidar", lidar, "lidar model");
    v("vehicle", vehicle, "vehicle model");
    v("place_recognition", place_recognition, "simulated loop closures");
    v("end_run_on_collision", end_run_on_collision, "a collision ends the run");
  }
  void Validate(ConfigErrors& e) const;
  // Builds the world and checks the start pose against it (mesh readable, start free).
  Status Preflight() const;
};

struct ScanSample {
  SimTime stamp;
  uint64_t seq = 0;
  Transform T_W_S;  // true sensor pose
  Transform T_O_S;  // odometry sensor pose at capture
  std::vector<Eigen::Vector3f> points_S;
};

struct CollisionEvent {
  SimTime stamp;
  Vector3 position_W;
  double penetration_m = 0.0;  // radius minus the distance to the surface
  uint32_t count = 0;          // collisions so far, this one included
};

struct SimulatorOutput {
  std::vector<ScanSample> scans;
  std::vector<CollisionEvent> collisions;
  std::vector<LoopClosureEvent> loop_closures;  // due for delivery
  void clear() {
    scans.clear();
    collisions.clear();
    loop_closures.clear();
  }
};

class Simulator {
 public:
  // Builds (or loads) the world and its mesh index; fails with the reason of whichever part
  // is wrong (mesh, start pose, Embree).
  static Result<std::unique_ptr<Simulator>> Create(const SensingConfig& config, uint64_t seed);

  // The planner's set-point in the odometry frame. It is mapped to the world through the
  // current drift at every sub-step, as a real vehicle's controller tracks an odometry target.
  void SetCommand(const Pose4Dof& target_O, double max_speed_mps, bool hold);

  // Advances to `to` (> now()); the first call with now() == 0 and to == 0 captures the scan
  // at t = 0. Appends what happened to `out`.
  void AdvanceTo(SimTime to, SimulatorOutput& out);

  SimTime now() const { return now_; }
  const world::World& world() const { return world_; }
  const Lidar& lidar() const { return lidar_; }
  Pose4Dof true_pose_W() const { return vehicle_.pose_W(); }
  Pose4Dof odometry_pose_O() const { return drift_.Estimate(vehicle_.pose_W()); }
  Vector3 velocity_W() const { return vehicle_.velocity_W(); }
  const OdometryDrift& drift() const { return drift_; }
  uint32_t collisions() const { return collisions_; }
  bool in_collision() const { return in_collision_; }
  uint64_t scans() const { return scan_seq_; }
  // The generator's route, in the odometry frame (which coincides with the world at t = 0).
  std::vector<Vector3> RouteO() const { return world_.route; }

 private:
  Simulator(const SensingConfig& config, uint64_t seed, world::World world, world::MeshIndex index);
  void Integrate(SimTime to);
  void CheckCollision(SimulatorOutput& out);
  void Capture(SimulatorOutput& out);

  SensingConfig config_;
  world::World world_;
  world::MeshIndex index_;
  Lidar lidar_;
  Vehicle vehicle_;
  OdometryDrift drift_;
  PlaceRecognition place_recognition_;
  Rng lidar_rng_;
  SimTime now_ = SimTime::Zero();
  SimTime substep_;
  SimTime scan_period_;
  SimTime next_scan_ = SimTime::Zero();
  bool started_ = false;
  Pose4Dof target_O_;
  double max_speed_mps_ = 0.0;
  bool hold_ = true;
  uint32_t collisions_ = 0;
  bool in_collision_ = false;
  uint64_t scan_seq_ = 0;
};

}  // namespace glocal::sensing
