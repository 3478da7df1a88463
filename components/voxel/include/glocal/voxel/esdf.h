#pragma once

// Exact Euclidean signed-distance field (ESDF) of a TSDF layer, recomputed in batch.
//
// Per voxel of every allocated TSDF block the ESDF holds (voxels.h, EsdfVoxel):
//   state                    StateOf(tsdf voxel, occupied_distance_m);
//   distance_m               distance from the voxel centre to the nearest occupied voxel
//                            centre, clamped to max_distance_m (0 for occupied voxels); unknown
//                            voxels, inside or outside allocated blocks, count as free;
//   conservative_distance_m  the same with every unknown voxel (also those outside allocated
//                            blocks) counted as an obstacle, so 0 for unknown and occupied
//                            voxels; 0 everywhere when the config's `conservative` is false
//                            (queries under the conservative policy then see no free space).
// Distances are exact (not quasi-Euclidean as in voxblox): a separable exact Euclidean distance
// transform (Felzenszwalb & Huttenlocher 2012) on squared integer voxel distances over a dense
// box around the blocks. Blocks farther apart than the max distance are processed in separate
// boxes, so sparse layers cost what their clusters of blocks cost, not their bounding box.
// Blocks and lines of the transform are split over threads, each owned by one thread: the result
// does not depend on the thread count.

#include <cstdint>
#include <vector>

#include "glocal/common/config.h"
#include "glocal/voxel/voxels.h"

namespace glocal::voxel {

struct EsdfConfig {
  double max_distance_m = 3.0;
  double occupied_distance_m = 0.1;
  bool conservative = true;
  int32_t threads = 2;

  template <class V>
  void VisitFields(V& v) {
    v("max_distance_m", max_distance_m, "distances are clamped to this");
    v("occupied_distance_m", occupied_distance_m,
      "TSDF voxels observed with a distance at or below this are occupied");
    v("conservative", conservative,
      "also compute conservative_distance_m (unknown space counts as obstacle)");
    v("threads", threads, "threads per update (results do not depend on it)");
  }
  void Validate(ConfigErrors& e) const;
};

// What an update did, blocks in IndexLess order.
struct EsdfUpdate {
  std::vector<BlockIndex> changed;  // ESDF blocks created or whose voxels differ from before
  std::vector<BlockIndex> removed;  // ESDF blocks removed because their TSDF block is gone
  uint64_t voxels = 0;              // ESDF voxels computed (allocated blocks x voxels per block)
};

class EsdfIntegrator {
 public:
  // The config must be valid (ValidateConfig); an invalid one aborts with its errors.
  explicit EsdfIntegrator(const EsdfConfig& config);

  const EsdfConfig& config() const { return config_; }

  // Recomputes the ESDF of the whole TSDF layer. Afterwards `esdf` has exactly the TSDF's
  // blocks. Both layers must have the same grid (an invariant; aborts otherwise). The result
  // depends only on the TSDF, never on the ESDF's previous content or on hash order.
  //
  // Not thread-safe: the dense boxes are members, reused across calls so a steady window does
  // not reallocate; one thread calls an integrator at a time.
  EsdfUpdate Update(const TsdfLayer& tsdf, EsdfLayer& esdf) const;

 private:
  struct Box {
    Eigen::Vector3i min_voxel;  // global index of dense cell (0, 0, 0)
    Eigen::Vector3i size;       // cells per axis
    size_t cells() const { return static_cast<size_t>(size.x()) * size.y() * size.z(); }
  };

  // Groups blocks (IndexLess-sorted) so that blocks of different groups cannot influence each
  // other's clamped distances; groups are lists of indices into `blocks`.
  std::vector<std::vector<size_t>> Clusters(const std::vector<BlockIndex>& blocks,
                                            const Grid& grid) const;
  // Computes one cluster and writes its ESDF blocks, appending the changed ones.
  void UpdateCluster(const TsdfLayer& tsdf, const std::vector<const TsdfBlock*>& blocks,
                     EsdfLayer& esdf, std::vector<BlockIndex>& changed) const;
  // In-place squared-distance transform of a grid whose cells are 0 at sites and far_ elsewhere.
  void SquaredDistanceTransform(const Box& box, std::vector<int32_t>& cells) const;
  // Transforms the lines of `count` cells from cells[first + k * line_step], k < lines, along
  // `stride` (one of the separable passes).
  void EnvelopePass(int32_t* first, int32_t lines, size_t line_step, int32_t count,
                    size_t stride) const;

  EsdfConfig config_;

  // Set per update from the grid: squared distances at or above far_ are beyond max distance.
  mutable int32_t far_ = 0;
  mutable std::vector<float> distance_of_squared_;  // metres, clamped, for squared [0, far_]

  // Scratch, reused across updates (see Update).
  mutable std::vector<int32_t> optimistic_;
  mutable std::vector<int32_t> conservative_;
  mutable std::vector<VoxelState> states_;  // per voxel of the cluster's blocks
};

}  // namespace glocal::voxel
