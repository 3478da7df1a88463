#pragma once

// Simulated odometry drift (paper Tab. "drift"), integrated in the body frame so that the error
// grows along the path and a yaw error turns the estimate about the robot. (The original
// left-multiplied a world-frame drift, which rotated the estimate about the world origin: the
// farther from the start, the larger the position error of the same yaw error.)
//
// Model, with D = T_O_W the transform from the true world frame W to the odometry frame O:
//  * O and W coincide at t = 0: D = identity.
//  * Every redraw_period_s, from t = 0 on, new constant biases are drawn from the stream
//    Rng(seed, "sensing/drift") in the order x, y, z, yaw: a body-frame velocity bias
//    b_B = (TruncN(0, sigma_xy), TruncN(0, sigma_xy), TruncN(0, sigma_z)) and a yaw-rate bias
//    w = TruncN(0, sigma_yaw), each truncated at truncate_sigmas. A bias drawn at a tick's start
//    time holds for the whole tick.
//  * Over a tick the estimated body pose moves by the true body-frame motion followed by the
//    bias, applied in the (estimated) body frame:
//      est_before = D * true_before
//      est_after  = est_before * (true_before^-1 * true_after) * (b_B * dt, w * dt)
//      D          = est_after * true_after^-1
//  * With every sigma 0 (DriftConfig::enabled() false) nothing is drawn or composed: D stays
//    the identity bit for bit.

#include <cstdint>

#include "glocal/common/drift.h"
#include "glocal/common/random.h"
#include "glocal/common/transform.h"

namespace glocal::sensing {

class OdometryDrift {
 public:
  // The config must be valid (ValidateConfig); an invalid one aborts with its errors.
  OdometryDrift(const DriftConfig& config, uint64_t seed);

  // Advances over the tick [t_s, t_s + dt_s] during which the true body moved from
  // true_pose_W_before to true_pose_W_after.
  void Step(double t_s, double dt_s, const Pose4Dof& true_pose_W_before,
            const Pose4Dof& true_pose_W_after);

  Pose4Dof T_O_W() const { return T_O_W_; }
  // The odometry's estimate of a true pose: T_O_W * true_pose_W.
  Pose4Dof Estimate(const Pose4Dof& true_pose_W) const { return T_O_W_ * true_pose_W; }
  const Vector3& bias_B() const { return bias_B_; }
  double yaw_bias() const { return yaw_bias_; }
  // How many bias sets have been drawn so far.
  uint64_t draws() const { return draws_; }
  const DriftConfig& config() const { return config_; }

 private:
  void Draw();

  DriftConfig config_;
  Rng rng_;
  Pose4Dof T_O_W_;
  Vector3 bias_B_ = Vector3::Zero();
  double yaw_bias_ = 0.0;
  uint64_t draws_ = 0;
};

}  // namespace glocal::sensing
