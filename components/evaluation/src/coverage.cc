#include "glocal/evaluation/coverage.h"

#include <cmath>
#include <limits>

#include "check.h"

namespace glocal::evaluation {

namespace {

// Shorter rays have no direction worth the name.
constexpr double kMinRayLengthM = 1e-9;

}  // namespace

CoverageGrid::CoverageGrid(const CoverageConfig& config, const Eigen::AlignedBox3d& task_box)
    : config_(config),
      index_(task_box, config.voxel_size_m),
      bounds_(index_.VoxelBounds()),
      observed_(index_.size()) {
  const ConfigErrors errors = ValidateConfig(config, "coverage");
  GLOCAL_EVAL_CHECK(errors.ok(), "invalid CoverageConfig:\n" << errors.ToString());
}

void CoverageGrid::IntegrateScan(const Transform& T_W_S, std::span<const float> x_S,
                                 std::span<const float> y_S, std::span<const float> z_S) {
  GLOCAL_EVAL_CHECK(
      x_S.size() == y_S.size() && x_S.size() == z_S.size(),
      "scan with " << x_S.size() << " x, " << y_S.size() << " y and " << z_S.size() << " z values");
  const Eigen::Matrix3d R = T_W_S.linear();
  const Vector3 origin = T_W_S.translation();
  for (size_t i = 0; i < x_S.size(); ++i) {
    const Vector3 p_S(x_S[i], y_S[i], z_S[i]);
    IntegrateRay(origin, R * p_S + origin);
  }
  ++scans_;
}

void CoverageGrid::IntegrateRay(const Vector3& origin_W, const Vector3& point_W) {
  const Vector3 ray = point_W - origin_W;
  const double length = ray.norm();
  if (!origin_W.allFinite() || !std::isfinite(length) || length < kMinRayLengthM) {
    ++skipped_points_;
    return;
  }
  ++rays_;
  const Vector3 dir = ray / length;
  if (length > config_.max_ray_length_m) {
    Traverse(origin_W, dir, config_.max_ray_length_m);
  } else {
    Traverse(origin_W, dir, length + config_.truncation_m);
  }
}

// Amanatides & Woo, "A fast voxel traversal algorithm for ray tracing" (1987): visits every
// voxel the segment passes through, in order, after clipping the segment to the grid.
void CoverageGrid::Traverse(const Vector3& origin, const Vector3& dir, double length) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double s = index_.voxel_size_m();
  const Vector3& lo = bounds_.min();
  const Vector3& hi = bounds_.max();

  double t_enter = 0.0;
  double t_exit = length;
  Eigen::Vector3d inv_dir;
  for (int k = 0; k < 3; ++k) {
    if (dir[k] == 0.0) {
      // Parallel to the slab: inside it (half-open, like the voxels) or never.
      if (origin[k] < lo[k] || origin[k] >= hi[k]) return;
      inv_dir[k] = kInf;
      continue;
    }
    inv_dir[k] = 1.0 / dir[k];
    double t0 = (lo[k] - origin[k]) * inv_dir[k];
    double t1 = (hi[k] - origin[k]) * inv_dir[k];
    if (t0 > t1) std::swap(t0, t1);
    t_enter = std::max(t_enter, t0);
    t_exit = std::min(t_exit, t1);
  }
  if (t_enter > t_exit) return;

  const Eigen::Vector3i dims = index_.dims();
  const Vector3 entry = origin + t_enter * dir;
  int idx[3];
  int step[3];
  double t_max[3];
  double t_delta[3];
  const int64_t stride[3] = {1, dims.x(), int64_t{dims.x()} * dims.y()};
  for (int k = 0; k < 3; ++k) {
    // The entry point lies on the grid's surface up to rounding; clamp into the grid.
    const double f = std::floor((entry[k] - lo[k]) / s);
    idx[k] = static_cast<int>(std::clamp(f, 0.0, static_cast<double>(dims[k] - 1)));
    step[k] = dir[k] > 0.0 ? 1 : (dir[k] < 0.0 ? -1 : 0);
    if (step[k] == 0) {
      t_max[k] = kInf;
      t_delta[k] = kInf;
    } else {
      const double boundary = lo[k] + (idx[k] + (step[k] > 0 ? 1 : 0)) * s;
      t_max[k] = (boundary - origin[k]) * inv_dir[k];
      t_delta[k] = s * std::abs(inv_dir[k]);
    }
  }
  int64_t linear = static_cast<int64_t>(index_.LinearUnchecked({idx[0], idx[1], idx[2]}));
  uint64_t newly_observed = 0;
  while (true) {
    newly_observed += observed_.Set(static_cast<uint64_t>(linear)) ? 1 : 0;
    const int k =
        t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    // An end exactly on a face belongs to the voxel above it (half-open voxels): marked when
    // moving up, not entered when moving down.
    if (t_max[k] > t_exit || (t_max[k] == t_exit && step[k] < 0)) break;
    idx[k] += step[k];
    if (idx[k] < 0 || idx[k] >= dims[k]) break;
    linear += step[k] * stride[k];
    // Accumulated: a ray crosses at most a few hundred faces, so the rounding stays ~1e-13 m.
    t_max[k] += t_delta[k];
  }
  observed_voxels_ += newly_observed;
}

}  // namespace glocal::evaluation
