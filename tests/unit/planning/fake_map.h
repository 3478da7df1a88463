#pragma once

// An analytic MapQuery for the planner's unit tests: axis-aligned obstacle boxes and observed
// boxes in the odometry frame. A voxel (of a 0.2 m grid) is occupied when its centre lies in an
// obstacle box, free when it lies in an observed box and in no obstacle, unknown otherwise
// (obstacles are known only where observed). Distances are exact distances to the nearest
// obstacle box. Collision checks follow MapQuery's rules (unobserved centres only inside the
// clearing sphere), segments sampled every centimetre.

#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "glocal/planning/map_query.h"

namespace glocal::planning::test {

class FakeMap final : public MapQuery {
 public:
  FakeMap();

  void AddObstacle(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);
  void AddObserved(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);
  void ClearObserved() { observed_.clear(); }
  void SetClearingSphere(const Eigen::Vector3d& centre, double radius);

  bool Observed(const Eigen::Vector3d& p) const;
  // Distance to the nearest obstacle box (infinity without obstacles).
  double DistanceToObstacles(const Eigen::Vector3d& p) const;

  const voxel::Grid& grid() const override { return grid_; }
  bool SphereTraversable(const Eigen::Vector3d& p_O, double radius_m) const override;
  bool SegmentTraversable(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O,
                          double radius_m) const override;
  bool SegmentTraversableOptimistic(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O,
                                    double radius_m) const override;
  bool SegmentObservedFree(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O,
                           double radius_m) const override;
  std::optional<double> WindowDistance(const Eigen::Vector3d& p_O) const override;
  voxel::VoxelState GainState(const voxel::VoxelIndex& v_O) const override;

  mutable size_t segment_checks = 0;

 private:
  bool Sphere(const Eigen::Vector3d& p, double radius, Unobserved unobserved) const;
  bool Segment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
               Unobserved unobserved) const;

  voxel::Grid grid_;
  std::vector<Eigen::AlignedBox3d> obstacles_;
  std::vector<Eigen::AlignedBox3d> observed_;
  std::optional<Eigen::Vector3d> clearing_centre_;
  double clearing_radius_ = 0.0;
};

}  // namespace glocal::planning::test
