#pragma once

// What the frontier service keeps of a finished submap (paper §"Submap Frontiers"), computed
// once on arrival: its frontier candidates and a compact mask of its observed voxels.
//
// A frontier is an unknown voxel next to an observed free voxel; the submap that observed the
// free voxel owns it. A submap's candidates are every unknown voxel 26-adjacent to any of its
// free voxels: all of its free space is a seed, so nothing depends on where the submap's origin
// lies (the original flood-filled from the origin voxel only and lost every frontier whose free
// space it could not reach from there: ethz-asl/glocal_exploration#32). Cost: one pass over the
// submap's voxels, O(voxels).

#include <algorithm>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "glocal/common/config.h"
#include "glocal/voxel/grid.h"
#include "glocal/voxel/submap.h"

namespace glocal::frontiers {

struct CandidateConfig {
  // Free: observed with a TSDF distance above this (the original: one voxel, 0.2 m).
  double free_distance_m = 0.2;

  template <class V>
  void VisitFields(V& v) {
    v("free_distance_m", free_distance_m,
      "a voxel observed with a TSDF distance above this is free (frontier seeds)");
  }
  void Validate(ConfigErrors& e) const;
};

// One bit per voxel of the observed blocks of a layer: observed (observations > 0) or not.
class ObservedMask {
 public:
  explicit ObservedMask(const voxel::TsdfLayer& layer);

  bool Observed(const voxel::VoxelIndex& v) const;
  // Lookups that remember the previous one's block: a run of nearby voxels costs one hash
  // lookup per block instead of one per voxel. Valid while the mask lives.
  class Lookup {
   public:
    explicit Lookup(const ObservedMask& mask) : mask_(&mask) {}
    bool Observed(const voxel::VoxelIndex& v);

   private:
    const ObservedMask* mask_;
    bool have_block_ = false;
    voxel::BlockIndex block_ = voxel::BlockIndex::Zero();
    const uint64_t* words_ = nullptr;  // null: the block has nothing observed
  };
  const voxel::Grid& grid() const { return grid_; }
  // Blocks with at least one observed voxel, IndexLess order.
  const std::vector<voxel::BlockIndex>& blocks() const { return blocks_; }
  // Axis-aligned bounds of the observed voxels' cubes (empty when nothing is observed).
  const Eigen::AlignedBox3d& bounds() const { return bounds_; }
  size_t MemoryBytes() const;

 private:
  voxel::Grid grid_;
  std::vector<voxel::BlockIndex> blocks_;
  std::unordered_map<voxel::BlockIndex, std::vector<uint64_t>, voxel::IndexHash> bits_;
  Eigen::AlignedBox3d bounds_;
};

// The unknown (not observed()) voxels 26-adjacent to the voxels `is_free` accepts, IndexLess
// order, no duplicates; for any layer of voxels with observed() (a TSDF, or its wire copy).
template <class VoxelT, class IsFree>
std::vector<voxel::VoxelIndex> CandidatesOf(const voxel::Layer<VoxelT>& layer, IsFree is_free) {
  const voxel::Grid& grid = layer.grid();
  const int32_t voxels = grid.voxels_per_block();
  std::vector<voxel::VoxelIndex> out;
  for (const voxel::BlockIndex& b : layer.SortedBlocks()) {
    const auto& block = *layer.Find(b);
    for (int32_t i = 0; i < voxels; ++i) {
      if (!is_free(block.at(i))) continue;
      const voxel::VoxelIndex centre = grid.GlobalOf(b, grid.Unlinear(i));
      for (int32_t dz = -1; dz <= 1; ++dz) {
        for (int32_t dy = -1; dy <= 1; ++dy) {
          for (int32_t dx = -1; dx <= 1; ++dx) {
            if (dx == 0 && dy == 0 && dz == 0) continue;
            const voxel::VoxelIndex n = centre + voxel::VoxelIndex(dx, dy, dz);
            const VoxelT* neighbour = layer.FindVoxel(n);
            if (neighbour == nullptr || !neighbour->observed()) out.push_back(n);
          }
        }
      }
    }
  }
  std::sort(out.begin(), out.end(), voxel::IndexLess);
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// The unknown voxels 26-adjacent to the layer's free voxels (observed, TSDF distance above
// free_distance_m), IndexLess order, no duplicates.
std::vector<voxel::VoxelIndex> ComputeCandidates(const voxel::TsdfLayer& layer,
                                                 const CandidateConfig& config);

struct SubmapFrontiers {
  uint32_t id = 0;
  Pose4Dof T_O_M_odometry;  // the submap's pose at creation
  ObservedMask observed;
  std::vector<voxel::VoxelIndex> candidates_M;  // ComputeCandidates of its TSDF, in M
};

// The config must be valid (ValidateConfig); an invalid one aborts.
SubmapFrontiers ComputeSubmapFrontiers(const voxel::Submap& submap, const CandidateConfig& config);

}  // namespace glocal::frontiers
