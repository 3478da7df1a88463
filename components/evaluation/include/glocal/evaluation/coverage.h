#pragma once

// Ground-truth coverage: which voxels of the task box the lidar has observed, integrated at
// the TRUE sensor poses so the score does not depend on the robot's drift or its maps. This
// reproduces the paper's evaluation (a voxblox server fed with the same clouds at their true
// poses, counting voxels with weight > 0 whose centre lies in the evaluation box): a voxel is
// observed once any ray passes through it on its way from the sensor to the return plus
// truncation_m beyond it. Rays longer than max_ray_length_m are cut there and mark no surface
// band (voxblox's clearing rays).

#include <cstdint>
#include <span>

#include <Eigen/Geometry>

#include "glocal/common/config.h"
#include "glocal/common/transform.h"
#include "glocal/evaluation/grid.h"

namespace glocal::evaluation {

struct CoverageConfig {
  double voxel_size_m = 0.2;
  double truncation_m = 0.6;
  double max_ray_length_m = 10.0;

  template <class V>
  void VisitFields(V& v) {
    v("voxel_size_m", voxel_size_m, "edge of a ground-truth voxel (the paper: 0.2)");
    v("truncation_m", truncation_m, "rays mark voxels this far beyond their return (0.6)");
    v("max_ray_length_m", max_ray_length_m,
      "longer rays are cut here and mark no surface band (10)");
  }
  void Validate(ConfigErrors& e) const {
    e.Check(voxel_size_m > 0.0, "voxel_size_m", voxel_size_m, "must be > 0");
    e.Check(truncation_m >= 0.0, "truncation_m", truncation_m, "must be >= 0");
    e.Check(max_ray_length_m > 0.0, "max_ray_length_m", max_ray_length_m, "must be > 0");
  }
};

class CoverageGrid {
 public:
  // The config must validate and (task_box, voxel_size_m) must pass GridIndex::Check; both
  // are asserted.
  CoverageGrid(const CoverageConfig& config, const Eigen::AlignedBox3d& task_box);

  // One scan: points in the sensor frame S (structure of arrays, equal lengths asserted),
  // T_W_S the TRUE sensor pose. Non-finite points and points at the sensor origin are skipped
  // (counted in skipped_points()). Voxels outside the box are ignored.
  void IntegrateScan(const Transform& T_W_S, std::span<const float> x_S, std::span<const float> y_S,
                     std::span<const float> z_S);
  // One ray from origin_W to the return point_W, with the same rules as IntegrateScan.
  void IntegrateRay(const Vector3& origin_W, const Vector3& point_W);

  uint64_t observed_voxels() const { return observed_voxels_; }
  double observed_volume_m3() const {
    return static_cast<double>(observed_voxels_) * index_.voxel_volume_m3();
  }
  // The box's volume, not the voxels' (the two differ when the box is not a whole number of
  // voxels; then coverage() can slightly exceed 1).
  double box_volume_m3() const { return index_.box().volume(); }
  // observed_volume_m3 / box_volume_m3: the paper's "observed volume [%]" / 100.
  double coverage() const { return observed_volume_m3() / box_volume_m3(); }
  bool Observed(uint64_t linear) const { return observed_.Test(linear); }
  const VoxelBitset& observed() const { return observed_; }
  const GridIndex& index() const { return index_; }
  const CoverageConfig& config() const { return config_; }

  uint64_t scans() const { return scans_; }
  uint64_t rays() const { return rays_; }
  uint64_t skipped_points() const { return skipped_points_; }
  uint64_t memory_bytes() const { return observed_.memory_bytes(); }

 private:
  // Marks every voxel the segment origin + t * dir, t in [0, length], passes through.
  void Traverse(const Vector3& origin, const Vector3& dir, double length);

  CoverageConfig config_;
  GridIndex index_;
  Eigen::AlignedBox3d bounds_;  // index_.VoxelBounds()
  VoxelBitset observed_;
  uint64_t observed_voxels_ = 0;
  uint64_t scans_ = 0;
  uint64_t rays_ = 0;
  uint64_t skipped_points_ = 0;
};

}  // namespace glocal::evaluation
