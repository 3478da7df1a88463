#pragma once

// Index math of block-hashed voxel maps. A map is a regular grid of cubic voxels (edge
// voxel_size_m) whose voxel (i, j, k) covers [i, i+1) x [j, j+1) x [k, k+1) voxel lengths and has
// its centre at (i + 0.5) * voxel_size_m; voxels are grouped in blocks of voxels_per_side^3.
// Global voxel indices are plain int32 triples; a block's index is the floor division of its
// voxels' indices, so negative coordinates need no special case at the call site.

#include <cstddef>
#include <cstdint>
#include <functional>

#include <Eigen/Core>

#include "glocal/common/config.h"

namespace glocal::voxel {

using VoxelIndex = Eigen::Vector3i;  // global voxel index
using BlockIndex = Eigen::Vector3i;

struct IndexHash {
  size_t operator()(const Eigen::Vector3i& i) const {
    // Large primes (Teschner et al. 2003); only bucket placement depends on it, never results.
    return static_cast<size_t>(static_cast<uint32_t>(i.x()) * 73856093u ^
                               static_cast<uint32_t>(i.y()) * 19349669u ^
                               static_cast<uint32_t>(i.z()) * 83492791u);
  }
};

// Lexicographic (z, y, x) order: the one fixed order in which blocks are visited whenever the
// result could depend on it (publishing, hashing, exports).
inline bool IndexLess(const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
  if (a.z() != b.z()) return a.z() < b.z();
  if (a.y() != b.y()) return a.y() < b.y();
  return a.x() < b.x();
}

struct LayerConfig {
  double voxel_size_m = 0.2;
  int32_t voxels_per_side = 16;

  template <class V>
  void VisitFields(V& v) {
    v("voxel_size_m", voxel_size_m, "edge of a voxel");
    v("voxels_per_side", voxels_per_side, "edge of a block, in voxels (a power of two)");
  }
  void Validate(ConfigErrors& e) const;
};

// Floor division and the matching non-negative remainder.
inline int32_t FloorDiv(int32_t a, int32_t b) {
  const int32_t q = a / b;
  return (a % b != 0 && (a < 0) != (b < 0)) ? q - 1 : q;
}

class Grid {
 public:
  // Aborts unless voxels_per_side is a power of two in [2, 64] (LayerConfig::Validate).
  explicit Grid(const LayerConfig& config);

  double voxel_size() const { return voxel_size_; }
  double inv_voxel_size() const { return inv_voxel_size_; }
  int32_t voxels_per_side() const { return vps_; }
  int32_t voxels_per_block() const { return vps_ * vps_ * vps_; }
  double block_size() const { return voxel_size_ * vps_; }

  // The voxel containing p (points on a face belong to the voxel above).
  VoxelIndex VoxelOf(const Eigen::Vector3d& p) const {
    return (p * inv_voxel_size_).array().floor().cast<int32_t>();
  }
  Eigen::Vector3d Center(const VoxelIndex& v) const {
    return (v.cast<double>().array() + 0.5).matrix() * voxel_size_;
  }
  // (voxels_per_side is a power of two: an arithmetic shift is the floor division)
  BlockIndex BlockOf(const VoxelIndex& v) const {
    return {v.x() >> shift_, v.y() >> shift_, v.z() >> shift_};
  }
  BlockIndex BlockOfPoint(const Eigen::Vector3d& p) const { return BlockOf(VoxelOf(p)); }
  // Index within its block, each coordinate in [0, voxels_per_side).
  Eigen::Vector3i LocalOf(const VoxelIndex& v) const {
    return {v.x() & (vps_ - 1), v.y() & (vps_ - 1), v.z() & (vps_ - 1)};
  }
  // Linear index of a local index: x + vps * (y + vps * z) (the wire layout of mapping.idl).
  int32_t Linear(const Eigen::Vector3i& local) const {
    return local.x() + vps_ * (local.y() + vps_ * local.z());
  }
  Eigen::Vector3i Unlinear(int32_t linear) const {
    return {linear % vps_, (linear / vps_) % vps_, linear / (vps_ * vps_)};
  }
  VoxelIndex GlobalOf(const BlockIndex& block, const Eigen::Vector3i& local) const {
    return block * vps_ + local;
  }
  // Corner of a block with the smallest coordinates.
  Eigen::Vector3d BlockOrigin(const BlockIndex& b) const { return b.cast<double>() * block_size(); }

 private:
  double voxel_size_;
  double inv_voxel_size_;
  int32_t vps_;
  int32_t shift_;  // log2(vps_)
};

}  // namespace glocal::voxel
