#include "fake_map.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace glocal::planning::test {

FakeMap::FakeMap() : grid_(voxel::LayerConfig{}) {}

void FakeMap::AddObstacle(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  obstacles_.emplace_back(lo, hi);
}

void FakeMap::AddObserved(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  observed_.emplace_back(lo, hi);
}

void FakeMap::SetClearingSphere(const Eigen::Vector3d& centre, double radius) {
  clearing_centre_ = centre;
  clearing_radius_ = radius;
}

bool FakeMap::Observed(const Eigen::Vector3d& p) const {
  return std::any_of(observed_.begin(), observed_.end(),
                     [&](const Eigen::AlignedBox3d& b) { return b.contains(p); });
}

double FakeMap::DistanceToObstacles(const Eigen::Vector3d& p) const {
  double d = std::numeric_limits<double>::infinity();
  for (const Eigen::AlignedBox3d& b : obstacles_) d = std::min(d, b.exteriorDistance(p));
  return d;
}

bool FakeMap::Sphere(const Eigen::Vector3d& p, double radius, Unobserved unobserved) const {
  if (!p.allFinite()) return false;
  if (!Observed(p)) {
    return UnobservedCountsAsFree(unobserved, p, clearing_centre_, clearing_radius_);
  }
  return DistanceToObstacles(p) >= radius;
}

bool FakeMap::Segment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
                      Unobserved unobserved) const {
  ++segment_checks;
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.01)));
  for (int i = 0; i <= n; ++i) {
    if (!Sphere(a + (b - a) * (static_cast<double>(i) / n), radius, unobserved)) return false;
  }
  return true;
}

bool FakeMap::SphereTraversable(const Eigen::Vector3d& p_O, double radius_m) const {
  return Sphere(p_O, radius_m, Unobserved::kClearing);
}

bool FakeMap::SegmentTraversable(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O,
                                 double radius_m) const {
  return Segment(a_O, b_O, radius_m, Unobserved::kClearing);
}

bool FakeMap::SegmentTraversableOptimistic(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O,
                                           double radius_m) const {
  return Segment(a_O, b_O, radius_m, Unobserved::kFree);
}

bool FakeMap::SegmentObservedFree(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O,
                                  double radius_m) const {
  return Segment(a_O, b_O, radius_m, Unobserved::kBlocked);
}

std::optional<double> FakeMap::WindowDistance(const Eigen::Vector3d& p_O) const {
  if (!Observed(p_O)) return std::nullopt;
  return DistanceToObstacles(p_O);
}

voxel::VoxelState FakeMap::GainState(const voxel::VoxelIndex& v_O) const {
  const Eigen::Vector3d c = grid_.Center(v_O);
  if (!Observed(c)) return voxel::VoxelState::kUnknown;
  const bool occupied = std::any_of(obstacles_.begin(), obstacles_.end(),
                                    [&](const Eigen::AlignedBox3d& b) { return b.contains(c); });
  return occupied ? voxel::VoxelState::kOccupied : voxel::VoxelState::kFree;
}

}  // namespace glocal::planning::test
