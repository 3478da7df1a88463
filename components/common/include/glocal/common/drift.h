#pragma once

// The odometry drift model's parameters (paper Tab. "drift"). Shared: the simulator draws the
// drift from it, and consumers that predict pose uncertainty (the sliding window's
// `uncertainty` expiry policy) read the same numbers. Levels live in config/drift/<level>.yaml.
//
// Model: every redraw_period_s, new constant biases are drawn from zero-mean Gaussians
// truncated at truncate_sigmas: a linear velocity bias b_B (x, y, z) in the body frame and a
// yaw-rate bias. The odometry integrates the true body velocity plus b_B along its own
// (drifting) heading, and the true yaw rate plus the yaw bias, so the error grows along the
// path and yaw error turns the estimate about the robot, not about the world origin.

#include <string>

#include "glocal/common/config.h"

namespace glocal {

struct DriftConfig {
  std::string level = "none";    // name, for records
  double sigma_xy_mps = 0.0;     // body-frame velocity bias, x and y
  double sigma_z_mps = 0.0;      // body-frame velocity bias, z
  double sigma_yaw_radps = 0.0;  // yaw-rate bias
  double redraw_period_s = 10.0;
  double truncate_sigmas = 3.0;

  template <class V>
  void VisitFields(V& v) {
    v("level", level, "name of the level (none, light, moderate, strong, severe)");
    v("sigma_xy_mps", sigma_xy_mps, "std of the x and y velocity biases, body frame");
    v("sigma_z_mps", sigma_z_mps, "std of the z velocity bias, body frame");
    v("sigma_yaw_radps", sigma_yaw_radps, "std of the yaw-rate bias");
    v("redraw_period_s", redraw_period_s, "biases are redrawn this often");
    v("truncate_sigmas", truncate_sigmas, "draws beyond this many sigmas are redrawn");
  }
  void Validate(ConfigErrors& e) const {
    e.Check(!level.empty(), "level", level, "must not be empty");
    e.Check(sigma_xy_mps >= 0.0, "sigma_xy_mps", sigma_xy_mps, "must be >= 0");
    e.Check(sigma_z_mps >= 0.0, "sigma_z_mps", sigma_z_mps, "must be >= 0");
    e.Check(sigma_yaw_radps >= 0.0, "sigma_yaw_radps", sigma_yaw_radps, "must be >= 0");
    e.Check(redraw_period_s > 0.0, "redraw_period_s", redraw_period_s, "must be > 0");
    e.Check(truncate_sigmas > 0.0, "truncate_sigmas", truncate_sigmas, "must be > 0");
  }
  bool enabled() const { return sigma_xy_mps > 0.0 || sigma_z_mps > 0.0 || sigma_yaw_radps > 0.0; }
};

}  // namespace glocal
