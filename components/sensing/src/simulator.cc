#include "glocal/sensing/simulator.h"

#include <algorithm>
#include <cmath>

namespace glocal::sensing {

void SensingConfig::Validate(ConfigErrors& e) const {
  // Nested configs validate themselves; these are the constraints between them.
  const double substep_ns = 1e9 / vehicle.rate_hz;
  e.Check(vehicle.rate_hz <= 0.0 || std::abs(substep_ns - std::round(substep_ns)) < 1e-6,
          "vehicle.rate_hz", vehicle.rate_hz, "must give a whole number of nanoseconds per step");
  const double scan_ns = 1e9 / lidar.rate_hz;
  e.Check(lidar.rate_hz <= 0.0 || std::abs(scan_ns - std::round(scan_ns)) < 1e-6, "lidar.rate_hz",
          lidar.rate_hz, "must give a whole number of nanoseconds per scan");
  const int64_t rays = int64_t{lidar.num_beams} * lidar.points_per_revolution;
  e.Check(rays <= 65536, "lidar.points_per_revolution", lidar.points_per_revolution,
          "num_beams x points_per_revolution must fit a LidarScan (65536 points)");
}

// The same checks the simulator makes when it starts, so the launcher and the process agree.
Status SensingConfig::Preflight() const {
  auto simulator = Simulator::Create(*this, 1);
  return simulator.ok() ? Status::Ok() : Status(Error{simulator.reason()});
}

Result<std::unique_ptr<Simulator>> Simulator::Create(const SensingConfig& config, uint64_t seed) {
  auto world = world::BuildWorld(config.world);
  if (!world.ok()) return Error{"world: " + world.reason()};
  auto index = world::MeshIndex::Create(world->mesh);
  if (!index.ok()) return Error{"world: " + index.reason()};
  const double clearance = index->Distance(world->start.position(), 2.0 * config.vehicle.radius_m);
  if (clearance <= config.vehicle.radius_m) {
    return Error{"world: the vehicle (radius " + std::to_string(config.vehicle.radius_m) +
                 " m) touches the mesh at the start pose (" + std::to_string(clearance) +
                 " m from the surface)"};
  }
  return std::unique_ptr<Simulator>(
      new Simulator(config, seed, std::move(world).value(), std::move(index).value()));
}

Simulator::Simulator(const SensingConfig& config, uint64_t seed, world::World world,
                     world::MeshIndex index)
    : config_(config),
      world_(std::move(world)),
      index_(std::move(index)),
      lidar_(config.lidar),
      vehicle_(config.vehicle, world_.start),
      drift_(config.drift, seed),
      place_recognition_(config.place_recognition, seed),
      lidar_rng_(seed, "sensing/lidar_noise"),
      substep_(SimTime::FromNanoseconds(std::llround(1e9 / config.vehicle.rate_hz))),
      scan_period_(SimTime::FromNanoseconds(std::llround(1e9 / config.lidar.rate_hz))),
      target_O_(world_.start) {}

void Simulator::SetCommand(const Pose4Dof& target_O, double max_speed_mps, bool hold) {
  target_O_ = target_O;
  max_speed_mps_ = max_speed_mps;
  hold_ = hold;
}

void Simulator::AdvanceTo(SimTime to, SimulatorOutput& out) {
  if (!started_) {
    started_ = true;
    CheckCollision(out);
    place_recognition_.Update(now_, vehicle_.pose_W());
    Capture(out);
    next_scan_ = scan_period_;
  }
  while (now_ < to) {
    // The next event: a vehicle sub-step boundary, a scan, or the end of the interval.
    const SimTime next_substep = SimTime::FromNanoseconds(
        (now_.nanoseconds() / substep_.nanoseconds() + 1) * substep_.nanoseconds());
    const SimTime next = std::min({to, next_substep, next_scan_});
    Integrate(next);
    CheckCollision(out);
    place_recognition_.Update(now_, vehicle_.pose_W());
    if (now_ == next_scan_) {
      Capture(out);
      next_scan_ = next_scan_ + scan_period_;
    }
  }
  for (auto& c : place_recognition_.TakeDue(now_)) out.loop_closures.push_back(c);
}

void Simulator::Integrate(SimTime to) {
  const double dt = (to - now_).seconds();
  const Pose4Dof before = vehicle_.pose_W();
  if (hold_) {
    vehicle_.Hold();
  } else {
    // The odometry target as the world sees it now: T_W_O * target_O.
    vehicle_.SetTarget(drift_.T_O_W().Inverse() * target_O_, max_speed_mps_);
  }
  vehicle_.Step(dt);
  drift_.Step(now_.seconds(), dt, before, vehicle_.pose_W());
  now_ = to;
}

void Simulator::CheckCollision(SimulatorOutput& out) {
  const double radius = config_.vehicle.radius_m;
  const Vector3 p = vehicle_.pose_W().position();
  const double distance = index_.Distance(p, 2.0 * radius);
  const bool touching = distance <= radius;
  if (touching && !in_collision_) {
    ++collisions_;
    out.collisions.push_back({now_, p, radius - distance, collisions_});
  }
  in_collision_ = touching;
}

void Simulator::Capture(SimulatorOutput& out) {
  ScanSample scan;
  scan.stamp = now_;
  scan.seq = scan_seq_++;
  scan.T_W_S = vehicle_.pose_W().ToTransform() * lidar_.T_B_S();
  scan.T_O_S = odometry_pose_O().ToTransform() * lidar_.T_B_S();
  lidar_.Capture(index_, scan.T_W_S, lidar_rng_, scan.points_S);
  out.scans.push_back(std::move(scan));
}

}  // namespace glocal::sensing
