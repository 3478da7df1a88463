#pragma once

// Map queries the planners need, on TSDF/ESDF layers, in core types.
//
// Unknown space has two readings: kOptimistic treats it as free (the ESDF's distance_m),
// kConservative as an obstacle (conservative_distance_m, which the ESDF integrator computes
// only when its config's `conservative` is set; otherwise it is 0 and nothing is traversable).
//
// Collision checks judge a ball on the ESDF value d of the voxel containing its centre p. That
// value is the distance from the voxel's centre c to the nearest obstacle voxel centre (clamped
// to the ESDF's max distance, so never larger than the truth), and |p - c| is at most the
// voxel's half-diagonal h = sqrt(3)/2 * voxel_size. A ball of radius r is accepted when
// d >= r + h; then every obstacle voxel centre q has |p - q| >= |c - q| - h >= d - h >= r, i.e.
// no obstacle voxel centre lies strictly inside the ball. Consequently radii above
// max_distance - h are never accepted.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>

#include <Eigen/Core>

#include "glocal/voxel/voxels.h"

namespace glocal::voxel {

enum class Interpolation {
  kNearest,    // the voxel containing p
  kTrilinear,  // the 8 voxel centres around p
};

enum class UnknownSpace {
  kOptimistic,    // unknown counts as free
  kConservative,  // unknown counts as obstacle
};

// TSDF distance at p; nullopt if any voxel it needs is unallocated or unobserved.
std::optional<float> TsdfDistanceAt(const TsdfLayer& layer, const Eigen::Vector3d& p,
                                    Interpolation interpolation);

// ESDF distance at p under the policy; nullopt if any voxel it needs is unallocated. Unknown
// voxels inside blocks are answered (optimistic: their free-space distance; conservative: 0).
// Callers under the conservative policy should read nullopt as an obstacle.
std::optional<float> EsdfDistanceAt(const EsdfLayer& layer, const Eigen::Vector3d& p,
                                    Interpolation interpolation, UnknownSpace unknown);

// State of the voxel containing p; kUnknown outside allocated blocks.
VoxelState StateAt(const EsdfLayer& layer, const Eigen::Vector3d& p);

// Half the space diagonal of a voxel: how far a point can be from its voxel's centre.
inline double HalfDiagonal(const Grid& grid) { return 0.5 * std::sqrt(3.0) * grid.voxel_size(); }

// True if no obstacle voxel centre lies strictly inside the ball (see the top of this file):
// obstacles are occupied voxels, and under kConservative also unknown ones, including voxels
// outside allocated blocks. A centre outside every allocated block has no ESDF value: the answer
// is then false under kConservative and true under kOptimistic, without looking at nearby blocks
// (optimistic callers accept that nothing is known there). radius_m must be finite and >= 0.
bool IsSphereTraversable(const EsdfLayer& layer, const Eigen::Vector3d& centre, double radius_m,
                         UnknownSpace unknown);

// The balls IsSegmentTraversable checks along a-b: samples evenly at spacing s <= max_spacing_m
// (both ends included) with radius radius_m + s / 2, or the one ball (a, radius_m) for a
// zero-length segment. Calls ball(centre, radius) in order until it returns false; returns
// whether every call returned true. Map views over other layers sample segments with it, so
// they judge segments exactly as IsSegmentTraversable does.
bool AllSegmentBalls(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius_m,
                     double max_spacing_m,
                     const std::function<bool(const Eigen::Vector3d&, double)>& ball);
// True if no obstacle voxel centre lies strictly inside the capsule of radius radius_m around
// the segment a-b. The segment is sampled evenly at spacing s <= voxel_size / 2 (both ends
// included) and each sample is checked with IsSphereTraversable at radius radius_m + s / 2;
// every capsule point is within radius_m + s / 2 of a sample, hence the guarantee. Under
// kOptimistic, samples outside allocated blocks pass (as for spheres).
bool IsSegmentTraversable(const EsdfLayer& layer, const Eigen::Vector3d& a,
                          const Eigen::Vector3d& b, double radius_m, UnknownSpace unknown);

namespace query_detail {

// Amanatides & Woo 3-D DDA over the voxels of a grid, in voxel units (p / voxel_size, the same
// product Grid::VoxelOf floors). Each axis crosses exactly |VoxelOf(b) - VoxelOf(a)| faces, so
// the walk starts at VoxelOf(a), ends at VoxelOf(b) and never skips or repeats a voxel.
class RayWalk {
 public:
  // a and b must be finite and inside the int32 index range (aborts otherwise).
  RayWalk(const Grid& grid, const Eigen::Vector3d& a, const Eigen::Vector3d& b);

  const VoxelIndex& voxel() const { return voxel_; }

  // Moves to the next voxel; false when the current one is the last. Crossings are taken in
  // order of their ray parameter. Ties (the ray through an edge or corner, equal parameters):
  // points on a face belong to the voxel above it (Grid::VoxelOf), so the tied axes the ray
  // moves up along step together first, then the tied axes it moves down along. Exactly this
  // visits the voxels of the ray's points: VoxelOf of the crossing point is the voxel after the
  // upward steps.
  bool Step() {
    double t = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 3; ++i) {
      if (remaining_[i] > 0) t = std::min(t, t_next_[i]);
    }
    if (t == std::numeric_limits<double>::infinity()) return false;
    bool up = false;
    for (int i = 0; i < 3; ++i) up |= remaining_[i] > 0 && t_next_[i] == t && step_[i] > 0;
    for (int i = 0; i < 3; ++i) {
      if (remaining_[i] > 0 && t_next_[i] == t && (step_[i] > 0) == up) Advance(i);
    }
    return true;
  }

 private:
  void Advance(int axis) {
    voxel_[axis] += step_[axis];
    --remaining_[axis];
    UpdateNext(axis);
  }
  void UpdateNext(int axis) {
    // Recomputed from the start instead of accumulated, so tied crossings stay exactly equal.
    const double face = step_[axis] > 0 ? voxel_[axis] + 1.0 : static_cast<double>(voxel_[axis]);
    t_next_[axis] = remaining_[axis] > 0 ? (face - start_[axis]) / delta_[axis]
                                         : std::numeric_limits<double>::infinity();
  }

  Eigen::Vector3d start_;  // a in voxel units
  Eigen::Vector3d delta_;  // b - a in voxel units
  VoxelIndex voxel_;
  Eigen::Vector3i step_;       // direction per axis: -1, 0 or +1
  Eigen::Vector3i remaining_;  // faces still to cross per axis
  Eigen::Vector3d t_next_;     // ray parameter in [0, 1] of the next crossing per axis
};

}  // namespace query_detail

// Visits every voxel the segment from a to b passes through (the voxels VoxelOf of its points
// gives), in order from a, each exactly once; see RayWalk::Step for ties on edges and corners.
// visitor(const VoxelIndex&) returns false to stop. Returns the number of voxels visited,
// including the one that stopped the walk.
template <class Visitor>
size_t CastRay(const Grid& grid, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
               Visitor&& visitor) {
  query_detail::RayWalk walk(grid, a, b);
  size_t visited = 0;
  while (true) {
    ++visited;
    if (!visitor(static_cast<const VoxelIndex&>(walk.voxel()))) return visited;
    if (!walk.Step()) return visited;
  }
}

// The first voxel from a towards b whose ESDF state is occupied (kConservative: or unknown,
// including voxels outside allocated blocks); nullopt if the segment has none.
std::optional<VoxelIndex> FirstHit(const EsdfLayer& layer, const Eigen::Vector3d& a,
                                   const Eigen::Vector3d& b, UnknownSpace unknown);

}  // namespace glocal::voxel
