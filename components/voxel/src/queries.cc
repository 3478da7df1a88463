#include "glocal/voxel/queries.h"

#include <cstdlib>
#include <iostream>

namespace glocal::voxel {

namespace {

// Voxel coordinates beyond this would overflow the int32 indices (and blocks of them).
constexpr double kMaxVoxelCoordinate = static_cast<double>(1 << 30);

// Voxel lookups that remember the last block: neighbouring voxels are mostly in one block.
template <class VoxelT>
class CachedLookup {
 public:
  explicit CachedLookup(const Layer<VoxelT>& layer) : layer_(layer) {}

  const VoxelT* Find(const VoxelIndex& v) {
    const Grid& grid = layer_.grid();
    const BlockIndex b = grid.BlockOf(v);
    if (!has_block_ || b != block_index_) {
      block_ = layer_.Find(b);
      block_index_ = b;
      has_block_ = true;
    }
    return block_ ? &block_->at(grid.Linear(grid.LocalOf(v))) : nullptr;
  }

 private:
  const Layer<VoxelT>& layer_;
  const Block<VoxelT>* block_ = nullptr;
  BlockIndex block_index_ = BlockIndex::Zero();
  bool has_block_ = false;
};

// Interpolates value(voxel) over the voxels p needs; nullopt as soon as value gives nullopt.
template <class VoxelT, class Value>
std::optional<float> Interpolate(const Layer<VoxelT>& layer, const Eigen::Vector3d& p,
                                 Interpolation interpolation, Value&& value) {
  const Grid& grid = layer.grid();
  CachedLookup<VoxelT> lookup(layer);
  if (interpolation == Interpolation::kNearest) {
    return value(lookup.Find(grid.VoxelOf(p)));
  }
  // Voxel centres sit at half-integers in voxel units, so shifting by 0.5 puts them on integers.
  const Eigen::Vector3d q = p * grid.inv_voxel_size() - Eigen::Vector3d::Constant(0.5);
  const Eigen::Vector3d floor = q.array().floor();
  const VoxelIndex base = floor.cast<int32_t>();
  const Eigen::Vector3d f = q - floor;
  double sum = 0.0;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3i offset(corner & 1, (corner >> 1) & 1, (corner >> 2) & 1);
    const std::optional<float> d = value(lookup.Find(base + offset));
    if (!d) return std::nullopt;
    double w = 1.0;
    for (int i = 0; i < 3; ++i) w *= offset[i] ? f[i] : 1.0 - f[i];
    sum += w * static_cast<double>(*d);
  }
  return static_cast<float>(sum);
}

float EsdfValue(const EsdfVoxel& v, UnknownSpace unknown) {
  return unknown == UnknownSpace::kOptimistic ? v.distance_m : v.conservative_distance_m;
}

void CheckPoint(const Grid& grid, const Eigen::Vector3d& p) {
  if (!p.allFinite() || (p * grid.inv_voxel_size()).cwiseAbs().maxCoeff() >= kMaxVoxelCoordinate) {
    Die("map query: point is not finite or outside the int32 voxel index range");
  }
}

}  // namespace

std::optional<float> TsdfDistanceAt(const TsdfLayer& layer, const Eigen::Vector3d& p,
                                    Interpolation interpolation) {
  CheckPoint(layer.grid(), p);
  return Interpolate(layer, p, interpolation, [](const TsdfVoxel* v) -> std::optional<float> {
    if (v == nullptr || !v->observed()) return std::nullopt;
    return v->distance_m();
  });
}

std::optional<float> EsdfDistanceAt(const EsdfLayer& layer, const Eigen::Vector3d& p,
                                    Interpolation interpolation, UnknownSpace unknown) {
  CheckPoint(layer.grid(), p);
  return Interpolate(layer, p, interpolation,
                     [unknown](const EsdfVoxel* v) -> std::optional<float> {
                       if (v == nullptr) return std::nullopt;
                       return EsdfValue(*v, unknown);
                     });
}

VoxelState StateAt(const EsdfLayer& layer, const Eigen::Vector3d& p) {
  CheckPoint(layer.grid(), p);
  const EsdfVoxel* v = layer.FindVoxel(layer.grid().VoxelOf(p));
  return v ? v->state : VoxelState::kUnknown;
}

bool IsSphereTraversable(const EsdfLayer& layer, const Eigen::Vector3d& centre, double radius_m,
                         UnknownSpace unknown) {
  if (!std::isfinite(radius_m) || radius_m < 0.0) Die("map query: sphere radius must be finite and >= 0");
  CheckPoint(layer.grid(), centre);
  const EsdfVoxel* v = layer.FindVoxel(layer.grid().VoxelOf(centre));
  if (v == nullptr) return unknown == UnknownSpace::kOptimistic;
  return static_cast<double>(EsdfValue(*v, unknown)) >= radius_m + HalfDiagonal(layer.grid());
}

bool IsSegmentTraversable(const EsdfLayer& layer, const Eigen::Vector3d& a,
                          const Eigen::Vector3d& b, double radius_m, UnknownSpace unknown) {
  if (!std::isfinite(radius_m) || radius_m < 0.0) Die("map query: segment radius must be finite and >= 0");
  CheckPoint(layer.grid(), a);
  CheckPoint(layer.grid(), b);
  return AllSegmentBalls(a, b, radius_m, 0.5 * layer.grid().voxel_size(),
                         [&](const Eigen::Vector3d& p, double r) {
                           return IsSphereTraversable(layer, p, r, unknown);
                         });
}

bool AllSegmentBalls(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius_m,
                     double max_spacing_m,
                     const std::function<bool(const Eigen::Vector3d&, double)>& ball) {
  const double length = (b - a).norm();
  if (length == 0.0) return ball(a, radius_m);
  const int64_t intervals = static_cast<int64_t>(std::ceil(length / max_spacing_m));
  const double n = static_cast<double>(intervals);
  const double inflated = radius_m + 0.5 * length / n;
  for (int64_t i = 0; i <= intervals; ++i) {
    if (!ball(a + (b - a) * (static_cast<double>(i) / n), inflated)) return false;
  }
  return true;
}

std::optional<VoxelIndex> FirstHit(const EsdfLayer& layer, const Eigen::Vector3d& a,
                                   const Eigen::Vector3d& b, UnknownSpace unknown) {
  CachedLookup<EsdfVoxel> lookup(layer);
  std::optional<VoxelIndex> hit;
  CastRay(layer.grid(), a, b, [&](const VoxelIndex& v) {
    const EsdfVoxel* voxel = lookup.Find(v);
    const VoxelState state = voxel ? voxel->state : VoxelState::kUnknown;
    if (state == VoxelState::kOccupied ||
        (unknown == UnknownSpace::kConservative && state == VoxelState::kUnknown)) {
      hit = v;
      return false;
    }
    return true;
  });
  return hit;
}

namespace query_detail {

RayWalk::RayWalk(const Grid& grid, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  CheckPoint(grid, a);
  CheckPoint(grid, b);
  start_ = a * grid.inv_voxel_size();
  const Eigen::Vector3d end = b * grid.inv_voxel_size();
  delta_ = end - start_;
  voxel_ = grid.VoxelOf(a);
  const VoxelIndex last = grid.VoxelOf(b);
  for (int i = 0; i < 3; ++i) {
    step_[i] = last[i] > voxel_[i] ? 1 : (last[i] < voxel_[i] ? -1 : 0);
    remaining_[i] = std::abs(last[i] - voxel_[i]);
    UpdateNext(i);
  }
}

}  // namespace query_detail

}  // namespace glocal::voxel
