#pragma once

// MapQuery over voxel layers: the sliding window's ESDF (odometry frame) and, for gains, the
// local area's voxel states. The planning node builds it over its mirrors; tests over hand-made
// layers. The layers are referenced, not copied, and must outlive the query.

#include <functional>
#include <optional>

#include <Eigen/Core>

#include "glocal/planning/map_query.h"
#include "glocal/voxel/voxels.h"

namespace glocal::planning {

class LayerMapQuery final : public MapQuery {
 public:
  // The local area's state of a voxel of the window's grid (kUnknown where it has not observed
  // it); empty: no local area.
  using LocalAreaState = std::function<voxel::VoxelState(const voxel::VoxelIndex&)>;

  explicit LayerMapQuery(const voxel::EsdfLayer& window_esdf, LocalAreaState local_area = {});

  // The clearing sphere (the robot's position, radius >= 0); none until set.
  void SetClearingSphere(const Eigen::Vector3d& centre_O, double radius_m);

  const voxel::Grid& grid() const override { return window_.grid(); }
  bool SphereTraversable(const Eigen::Vector3d& p_O, double radius_m) const override;
  bool SegmentTraversable(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O,
                          double radius_m) const override;
  bool SegmentTraversableOptimistic(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O,
                                    double radius_m) const override;
  bool SegmentObservedFree(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O,
                           double radius_m) const override;
  std::optional<double> WindowDistance(const Eigen::Vector3d& p_O) const override;
  voxel::VoxelState GainState(const voxel::VoxelIndex& v_O) const override;

 private:
  // A ball at p_O judged on the window's voxel; where the window has not observed it, as
  // `unobserved` says.
  bool Sphere(const Eigen::Vector3d& p_O, double radius_m, Unobserved unobserved) const;
  bool Segment(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O, double radius_m,
               Unobserved unobserved) const;

  const voxel::EsdfLayer& window_;
  LocalAreaState local_area_;
  std::optional<Eigen::Vector3d> clearing_centre_;
  double clearing_radius_ = 0.0;
};

}  // namespace glocal::planning
