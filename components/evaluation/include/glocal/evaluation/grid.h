#pragma once

// A dense voxel grid over an axis-aligned box, and a bitset over its voxels: the ground truth
// against which runs are scored.
//
// Conventions (tested in tests/unit/evaluation/grid_test.cc):
//  - The grid is anchored at the box's min corner: voxel i covers the half-open interval
//    [min + i * s, min + (i + 1) * s) on each axis, so a point on a voxel face belongs to the
//    voxel above it.
//  - The grid holds exactly the voxels whose centre min + (i + 1/2) * s lies inside the closed
//    box (the paper counts voxels whose centre is in the evaluation box). On an axis of extent
//    e that is n = floor(e / s + 1/2) voxels; a centre exactly on the max face is inside. The
//    voxels of the last layer may reach past the max face by up to s / 2 or stop short of it
//    by up to s / 2.
//  - Linear index = x + dims.x * (y + dims.y * z): x fastest, so a z layer is contiguous.

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "glocal/common/result.h"
#include "glocal/common/transform.h"

namespace glocal::evaluation {

class GridIndex {
 public:
  // 2^32 voxels: 512 MB per bitset; far beyond the paper's worlds.
  static constexpr uint64_t kMaxVoxels = uint64_t{1} << 32;
  static constexpr int64_t kMaxVoxelsPerAxis = int64_t{1} << 24;

  // Why (box, voxel_size_m) cannot make a grid: non-positive voxel size, an empty or
  // non-finite box, a box thinner than half a voxel, or more than kMaxVoxels voxels.
  static Status Check(const Eigen::AlignedBox3d& box, double voxel_size_m);
  // Aborts with Check()'s reason if the arguments are invalid.
  GridIndex(const Eigen::AlignedBox3d& box, double voxel_size_m);

  Eigen::Vector3i dims() const { return dims_; }
  uint64_t size() const { return size_; }
  double voxel_size_m() const { return voxel_size_m_; }
  double voxel_volume_m3() const { return voxel_size_m_ * voxel_size_m_ * voxel_size_m_; }
  const Eigen::AlignedBox3d& box() const { return box_; }
  const Vector3& origin() const { return box_.min(); }
  // The union of the grid's voxels: [min, min + dims * s].
  Eigen::AlignedBox3d VoxelBounds() const;

  bool Contains(const Eigen::Vector3i& index) const {
    return (index.array() >= 0).all() && (index.array() < dims_.array()).all();
  }
  // nullopt for an index outside the grid.
  std::optional<uint64_t> Linear(const Eigen::Vector3i& index) const;
  // Unchecked: index must be inside.
  uint64_t LinearUnchecked(const Eigen::Vector3i& index) const {
    return static_cast<uint64_t>(index.x()) +
           static_cast<uint64_t>(dims_.x()) *
               (static_cast<uint64_t>(index.y()) +
                static_cast<uint64_t>(dims_.y()) * static_cast<uint64_t>(index.z()));
  }
  Eigen::Vector3i FromLinear(uint64_t linear) const;
  // The voxel containing p (floor). Each component is clamped to [-1, dims] so that far or
  // non-finite points give a well-defined index outside the grid (NaN gives -1).
  Eigen::Vector3i IndexOf(const Vector3& p) const;
  Vector3 Center(const Eigen::Vector3i& index) const;

  // Same box, voxel size and therefore the same voxels.
  bool operator==(const GridIndex& other) const;

 private:
  Eigen::AlignedBox3d box_;
  double voxel_size_m_;
  Eigen::Vector3i dims_;
  uint64_t size_;
};

// One bit per voxel of a grid: 620 x 530 x 50 voxels take 2 MB.
class VoxelBitset {
 public:
  VoxelBitset() = default;
  explicit VoxelBitset(uint64_t size) : size_(size), words_((size + 63) / 64, 0) {}

  uint64_t size() const { return size_; }
  bool Test(uint64_t i) const { return (words_[i >> 6] >> (i & 63)) & 1u; }
  // Returns true if the bit was clear before.
  bool Set(uint64_t i) {
    uint64_t& word = words_[i >> 6];
    const uint64_t mask = uint64_t{1} << (i & 63);
    const bool was_clear = (word & mask) == 0;
    word |= mask;
    return was_clear;
  }
  uint64_t Count() const;
  // Number of bits set in both (same size asserted).
  uint64_t CountAnd(const VoxelBitset& other) const;
  const std::vector<uint64_t>& words() const { return words_; }
  uint64_t memory_bytes() const { return words_.size() * sizeof(uint64_t); }

 private:
  uint64_t size_ = 0;
  std::vector<uint64_t> words_;
};

}  // namespace glocal::evaluation
