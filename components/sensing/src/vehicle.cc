#include "glocal/sensing/vehicle.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdlib>
#include <iostream>

namespace glocal::sensing {

namespace {

// Closer than this, the target counts as reached and the state snaps onto it, so holding is
// exact instead of creeping by round-off.
constexpr double kSnapDistance_m = 1e-9;
constexpr double kSnapAngle_rad = 1e-12;

// With steps of dt and a speed change of at most u = deceleration * dt per step, the distance
// covered by applying speed s now and then braking fully is G(s) = dt * sum_k>=0 max(0, s - k*u).
// ApproachSpeed(d) is the largest s with G(s) <= d: on [n*u, (n+1)*u), G is linear.
double ApproachSpeed(double d, double deceleration, double dt) {
  if (d <= 0.0) return 0.0;
  const double u = deceleration * dt;
  const double m = d / (dt * u);
  double n = std::floor((std::sqrt(1.0 + 8.0 * m) - 1.0) / 2.0);
  while (n > 0.0 && n * (n + 1.0) / 2.0 > m) n -= 1.0;  // round-off guards
  while ((n + 1.0) * (n + 2.0) / 2.0 <= m) n += 1.0;
  return (d / dt + u * n * (n + 1.0) / 2.0) / (n + 1.0);
}

// Distance still covered after the current step when braking fully from speed s.
double StoppingDistance(double speed, double deceleration, double dt) {
  const double u = deceleration * dt;
  const double n = std::floor(speed / u);
  return dt * (n * speed - u * n * (n + 1.0) / 2.0);
}

}  // namespace

void VehicleConfig::Validate(ConfigErrors& e) const {
  e.Check(max_speed_mps > 0.0, "max_speed_mps", max_speed_mps, "must be > 0");
  e.Check(max_acceleration_mps2 > 0.0, "max_acceleration_mps2", max_acceleration_mps2,
          "must be > 0");
  e.Check(max_yaw_rate_radps > 0.0, "max_yaw_rate_radps", max_yaw_rate_radps, "must be > 0");
  e.Check(max_yaw_acceleration_radps2 > 0.0, "max_yaw_acceleration_radps2",
          max_yaw_acceleration_radps2, "must be > 0");
  e.Check(rate_hz > 0.0 && rate_hz <= 10000.0, "rate_hz", rate_hz, "must be in (0, 10000]");
  e.Check(radius_m > 0.0, "radius_m", radius_m, "must be > 0");
}

Vehicle::Vehicle(const VehicleConfig& config, const Pose4Dof& start_W)
    : config_(config),
      position_W_(start_W.position()),
      yaw_(start_W.yaw()),
      target_W_(start_W),
      speed_limit_mps_(config.max_speed_mps) {
  const ConfigErrors errors = ValidateConfig(config_, "vehicle");
  if (!errors.ok()) {
    std::cerr << "glocal: invalid VehicleConfig:\n" << errors.ToString();
    std::abort();
  }
}

void Vehicle::SetTarget(const Pose4Dof& target_W, double max_speed_mps) {
  target_W_ = target_W;
  speed_limit_mps_ =
      max_speed_mps <= 0.0 ? config_.max_speed_mps : std::min(max_speed_mps, config_.max_speed_mps);
}

void Vehicle::Hold() {
  const double dt = 1.0 / config_.rate_hz;
  const double speed = velocity_W_.norm();
  Vector3 stop = position_W_;
  if (speed > 0.0) {
    stop += velocity_W_ * (StoppingDistance(speed, config_.max_acceleration_mps2, dt) / speed);
  }
  const double turn =
      StoppingDistance(std::abs(yaw_rate_), config_.max_yaw_acceleration_radps2, dt);
  target_W_ = Pose4Dof(stop, yaw_ + std::copysign(turn, yaw_rate_));
  speed_limit_mps_ = config_.max_speed_mps;
}

void Vehicle::Step(double dt_s) {
  assert(dt_s > 0.0);
  const double a = config_.max_acceleration_mps2;
  const Vector3 error = target_W_.position() - position_W_;
  const double distance = error.norm();
  Vector3 desired = Vector3::Zero();
  if (distance > 0.0) {
    const double speed = std::min(speed_limit_mps_, ApproachSpeed(distance, a, dt_s));
    desired = error * (speed / distance);
  }
  Vector3 change = desired - velocity_W_;
  const double max_change = a * dt_s;
  const double change_norm = change.norm();
  if (change_norm > max_change) change *= max_change / change_norm;
  velocity_W_ += change;
  position_W_ += velocity_W_ * dt_s;
  if ((target_W_.position() - position_W_).norm() < kSnapDistance_m) {
    position_W_ = target_W_.position();
  }

  const double alpha = config_.max_yaw_acceleration_radps2;
  const double yaw_error = WrapAngle(target_W_.yaw() - yaw_);
  const double turn = std::abs(yaw_error);
  const double rate = std::min(config_.max_yaw_rate_radps, ApproachSpeed(turn, alpha, dt_s));
  const double desired_rate = std::copysign(rate, yaw_error);
  yaw_rate_ += std::clamp(desired_rate - yaw_rate_, -alpha * dt_s, alpha * dt_s);
  yaw_ = WrapAngle(yaw_ + yaw_rate_ * dt_s);
  if (std::abs(WrapAngle(target_W_.yaw() - yaw_)) < kSnapAngle_rad) yaw_ = target_W_.yaw();
}

Vector3 Vehicle::velocity_B() const { return YawRotation(-yaw_) * velocity_W_; }

bool Vehicle::AtTarget() const {
  return position_W_ == target_W_.position() && yaw_ == target_W_.yaw() &&
         velocity_W_ == Vector3::Zero() && yaw_rate_ == 0.0;
}

}  // namespace glocal::sensing
