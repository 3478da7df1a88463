#pragma once

// A kinematic multirotor with a 4-DoF body (position and yaw; roll and pitch stay zero). The
// position flies straight at the target under a speed and an acceleration limit, braking so it
// stops on the target without overshoot; the yaw turns the shortest way to the target yaw
// under a yaw-rate and a yaw-acceleration limit. Deterministic: plain double arithmetic.
//
// Braking profile: the speed changes by at most u = a*dt per step and the position moves by the
// new speed times dt (semi-implicit Euler). Applying speed s and then braking fully covers
// G(s) = dt * sum_k>=0 max(0, s - k*u) (about s^2 / (2a) + s*dt / 2); the vehicle applies the
// largest s with G(s) <= the distance left (so s <= sqrt(2*a*d)), which a full-braking step
// keeps feasible, and so lands exactly on the target and stops there.

#include "glocal/common/config.h"
#include "glocal/common/transform.h"

namespace glocal::sensing {

struct VehicleConfig {
  double max_speed_mps = 1.0;
  double max_acceleration_mps2 = 1.0;
  // 0.8 rad/s (46 deg/s): a 90-degree turn (the planner's yaw step) takes about 2.5 s, inside
  // the planner's 2 s + d / (1 m/s) re-plan timeout for a few metres of flight, and the heading
  // changes by at most 4.6 degrees between two 10 Hz scans, which keeps the snapshot scan model
  // (no motion distortion) a fair approximation.
  double max_yaw_rate_radps = 0.8;
  double max_yaw_acceleration_radps2 = 1.6;  // full yaw rate in 0.5 s
  double rate_hz = 100.0;
  double radius_m = 0.3;

  template <class V>
  void VisitFields(V& v) {
    v("max_speed_mps", max_speed_mps, "speed limit of the body");
    v("max_acceleration_mps2", max_acceleration_mps2, "limit of the norm of the acceleration");
    v("max_yaw_rate_radps", max_yaw_rate_radps, "yaw-rate limit");
    v("max_yaw_acceleration_radps2", max_yaw_acceleration_radps2, "yaw-acceleration limit");
    v("rate_hz", rate_hz, "integration rate: the simulator steps the vehicle every 1 / rate_hz");
    v("radius_m", radius_m, "radius of the body's collision sphere");
  }
  void Validate(ConfigErrors& e) const;
};

class Vehicle {
 public:
  // The config must be valid (ValidateConfig); an invalid one aborts with its errors. The
  // vehicle starts at rest, holding start_W.
  Vehicle(const VehicleConfig& config, const Pose4Dof& start_W);

  // Flies to target_W at up to max_speed_mps, which is capped at the config's limit (<= 0: the
  // config's limit). A new target while moving starts from the current velocity, so the
  // approach may bend or overshoot a target behind the vehicle; a straight approach from rest
  // never overshoots.
  void SetTarget(const Pose4Dof& target_W, double max_speed_mps);
  // Brakes at full deceleration along the current motion and stays where it stops.
  void Hold();
  // Advances by dt_s > 0 (the caller uses 1 / rate_hz).
  void Step(double dt_s);

  Pose4Dof pose_W() const { return Pose4Dof(position_W_, yaw_); }
  Vector3 velocity_W() const { return velocity_W_; }
  double yaw_rate() const { return yaw_rate_; }
  Vector3 velocity_B() const;
  const Pose4Dof& target_W() const { return target_W_; }
  double speed_limit_mps() const { return speed_limit_mps_; }
  // At rest exactly on the target pose.
  bool AtTarget() const;
  const VehicleConfig& config() const { return config_; }

 private:
  VehicleConfig config_;
  Vector3 position_W_;
  double yaw_;
  Vector3 velocity_W_ = Vector3::Zero();
  double yaw_rate_ = 0.0;
  Pose4Dof target_W_;
  double speed_limit_mps_;
};

}  // namespace glocal::sensing
