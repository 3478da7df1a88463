#include "glocal/planning/layer_map_query.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include "glocal/common/result.h"
#include "glocal/voxel/queries.h"

namespace glocal::planning {

LayerMapQuery::LayerMapQuery(const voxel::EsdfLayer& window_esdf, LocalAreaState local_area)
    : window_(window_esdf), local_area_(std::move(local_area)) {}

void LayerMapQuery::SetClearingSphere(const Eigen::Vector3d& centre_O, double radius_m) {
  if (!centre_O.allFinite() || !std::isfinite(radius_m) || radius_m < 0.0) {
    Die("map query: the clearing sphere must be finite with a radius >= 0");
  }
  clearing_centre_ = centre_O;
  clearing_radius_ = radius_m;
}

std::optional<double> LayerMapQuery::WindowDistance(const Eigen::Vector3d& p_O) const {
  if (!p_O.allFinite()) return std::nullopt;
  const voxel::EsdfVoxel* v = window_.FindVoxel(window_.grid().VoxelOf(p_O));
  if (v == nullptr || v->state == voxel::VoxelState::kUnknown) return std::nullopt;
  return static_cast<double>(v->distance_m);
}

bool LayerMapQuery::Sphere(const Eigen::Vector3d& p_O, double radius_m,
                           Unobserved unobserved) const {
  if (!p_O.allFinite() || !std::isfinite(radius_m) || radius_m < 0.0) return false;
  const voxel::EsdfVoxel* v = window_.FindVoxel(window_.grid().VoxelOf(p_O));
  if (v == nullptr || v->state == voxel::VoxelState::kUnknown) {
    return UnobservedCountsAsFree(unobserved, p_O, clearing_centre_, clearing_radius_);
  }
  return static_cast<double>(v->distance_m) >= radius_m + voxel::HalfDiagonal(window_.grid());
}

bool LayerMapQuery::Segment(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O, double radius_m,
                            Unobserved unobserved) const {
  if (!a_O.allFinite() || !b_O.allFinite() || !std::isfinite(radius_m) || radius_m < 0.0) {
    return false;
  }
  return voxel::AllSegmentBalls(
      a_O, b_O, radius_m, 0.5 * window_.grid().voxel_size(),
      [&](const Eigen::Vector3d& p, double r) { return Sphere(p, r, unobserved); });
}

bool LayerMapQuery::SphereTraversable(const Eigen::Vector3d& p_O, double radius_m) const {
  return Sphere(p_O, radius_m, Unobserved::kClearing);
}

bool LayerMapQuery::SegmentTraversable(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O,
                                       double radius_m) const {
  return Segment(a_O, b_O, radius_m, Unobserved::kClearing);
}

bool LayerMapQuery::SegmentTraversableOptimistic(const Eigen::Vector3d& a_O,
                                                 const Eigen::Vector3d& b_O,
                                                 double radius_m) const {
  return Segment(a_O, b_O, radius_m, Unobserved::kFree);
}

bool LayerMapQuery::SegmentObservedFree(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O,
                                        double radius_m) const {
  return Segment(a_O, b_O, radius_m, Unobserved::kBlocked);
}

voxel::VoxelState LayerMapQuery::GainState(const voxel::VoxelIndex& v_O) const {
  const voxel::EsdfVoxel* v = window_.FindVoxel(v_O);
  if (v != nullptr && v->state != voxel::VoxelState::kUnknown) return v->state;
  return local_area_ ? local_area_(v_O) : voxel::VoxelState::kUnknown;
}

}  // namespace glocal::planning
