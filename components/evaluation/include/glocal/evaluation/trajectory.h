#pragma once

// Drift metrics of a run: the true trajectory (world frame W) against the odometry estimate
// (frame O, which coincides with W at t = 0). The paper's "drift per 100 m" is the error
// reached when the robot has first flown 100 m (reference section 14), position_error_at_m(100).

#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "glocal/common/time.h"
#include "glocal/common/transform.h"

namespace glocal::evaluation {

struct TrajectorySample {
  SimTime t;
  Pose4Dof true_W;
  Pose4Dof estimate_O;
  double distance_m = 0.0;  // travelled along the true samples up to this one
};

class TrajectoryMetrics {
 public:
  // Samples come in time order (t never decreasing). A sample older than the last one is
  // rejected: false, and nothing changes.
  bool Add(SimTime t, const Pose4Dof& true_W, const Pose4Dof& estimate_O);

  bool empty() const { return samples_.empty(); }
  size_t size() const { return samples_.size(); }
  const std::vector<TrajectorySample>& samples() const { return samples_; }

  // Along the straight segments between true samples.
  double distance_m() const { return samples_.empty() ? 0.0 : samples_.back().distance_m; }
  // |p_est - p_true| and |wrap(yaw_est - yaw_true)| of the latest sample; 0 before the first.
  double position_error_m() const;
  double yaw_error_rad() const;
  double max_position_error_m() const { return max_position_error_m_; }
  double max_yaw_error_rad() const { return max_yaw_error_rad_; }

  // The error when the travelled distance first reached `distance_m`, interpolated linearly
  // between the two samples around that point (the error vector for position, the unwrapped
  // signed error for yaw); distance_m <= 0 gives the first sample's error. nullopt if the run
  // never travelled that far.
  std::optional<double> position_error_at_m(double distance_m) const;
  std::optional<double> yaw_error_at_m(double distance_m) const;

  // FNV-1a (64 bit) over the exact bit patterns of (t ns, x, y, z, yaw) of every TRUE sample,
  // each value as 8 little-endian bytes: the trajectory_hash of the reproducibility checks.
  uint64_t hash() const { return hash_; }

 private:
  // Index i of the first sample with distance >= distance_m and the interpolation weight of
  // sample i against sample i - 1 (1 at i = 0).
  std::optional<std::pair<size_t, double>> Locate(double distance_m) const;

  std::vector<TrajectorySample> samples_;
  double max_position_error_m_ = 0.0;
  double max_yaw_error_rad_ = 0.0;
  uint64_t hash_ = 0xcbf29ce484222325ULL;
};

// wrap(yaw_est - yaw_true), in [-pi, pi).
double SignedYawError(const TrajectorySample& sample);
Vector3 PositionError(const TrajectorySample& sample);  // p_est - p_true

}  // namespace glocal::evaluation
