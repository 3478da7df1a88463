#include "glocal/sensing/drift.h"

#include <cstdlib>
#include <iostream>

namespace glocal::sensing {

namespace {
// Tick start times come from integer nanoseconds; a redraw due at k * period must not slip to
// the next tick because of the conversion to seconds.
constexpr double kTimeTolerance_s = 1e-9;
}  // namespace

OdometryDrift::OdometryDrift(const DriftConfig& config, uint64_t seed)
    : config_(config), rng_(seed, "sensing/drift") {
  const ConfigErrors errors = ValidateConfig(config_, "drift");
  if (!errors.ok()) {
    std::cerr << "glocal: invalid DriftConfig:\n" << errors.ToString();
    std::abort();
  }
}

void OdometryDrift::Draw() {
  const double n = config_.truncate_sigmas;
  const double x = rng_.TruncatedNormal(0.0, config_.sigma_xy_mps, n);
  const double y = rng_.TruncatedNormal(0.0, config_.sigma_xy_mps, n);
  const double z = rng_.TruncatedNormal(0.0, config_.sigma_z_mps, n);
  yaw_bias_ = rng_.TruncatedNormal(0.0, config_.sigma_yaw_radps, n);
  bias_B_ = Vector3(x, y, z);
  ++draws_;
}

void OdometryDrift::Step(double t_s, double dt_s, const Pose4Dof& true_pose_W_before,
                         const Pose4Dof& true_pose_W_after) {
  if (!config_.enabled()) return;
  // Catches up on every redraw due by t_s, so the stream stays tied to sim time whatever the
  // tick period.
  while (static_cast<double>(draws_) * config_.redraw_period_s <= t_s + kTimeTolerance_s) Draw();
  const Pose4Dof motion_B = true_pose_W_before.Inverse() * true_pose_W_after;
  const Pose4Dof bias_step(bias_B_ * dt_s, yaw_bias_ * dt_s);
  const Pose4Dof estimate_after = T_O_W_ * true_pose_W_before * motion_B * bias_step;
  T_O_W_ = estimate_after * true_pose_W_after.Inverse();
}

}  // namespace glocal::sensing
