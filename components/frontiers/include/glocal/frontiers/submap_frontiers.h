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

// The unknown voxels 26-adjacent to the layer's free voxels, IndexLess order, no duplicates.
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
