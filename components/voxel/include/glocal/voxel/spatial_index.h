#pragma once

// Which submaps are where (paper §"Local Area"; reference §4.1): a coarse grid in the odometry
// frame O whose cells list the ids of the submaps that may have observed space in them. Every
// "which submaps are here" question (local area, map queries, registration pairs) goes through
// it, so nothing scans all submaps or all pairs.
//
// A submap covers, for each of its observed blocks, every cell touched by the O-frame bounding
// box of the block's 8 corners at the submap's pose: conservative at any yaw, with no cap on the
// span (the original CHECK-failed on large rotations). Poses change when the pose graph is
// optimized; the caller re-inserts a moved submap with Update() when it decides to.

#include <cstdint>
#include <map>
#include <span>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "glocal/common/config.h"
#include "glocal/common/transform.h"
#include "glocal/voxel/grid.h"

namespace glocal::voxel {

struct SpatialIndexConfig {
  // One block at 0.2 m x 16 in the original; here any positive size.
  double cell_size_m = 3.2;

  template <class V>
  void VisitFields(V& v) {
    v("cell_size_m", cell_size_m, "edge of a spatial-index cell in the odometry frame");
  }
  void Validate(ConfigErrors& e) const;
};

using CellIndex = Eigen::Vector3i;

class SpatialIndex {
 public:
  // The config must be valid (ValidateConfig); an invalid one aborts.
  explicit SpatialIndex(const SpatialIndexConfig& config);

  // Adds submap `id` at pose T_O_M, covering its blocks (indices in `grid`, in M; the blocks
  // with observed space). Aborts if the id is already indexed.
  void Insert(uint32_t id, const Pose4Dof& T_O_M, const Grid& grid,
              std::span<const BlockIndex> blocks_M);
  // Re-inserts an indexed submap at a new pose. Aborts if the id is not indexed.
  void Update(uint32_t id, const Pose4Dof& T_O_M, const Grid& grid,
              std::span<const BlockIndex> blocks_M);
  // Removes a submap in O(its cells); false if it was not indexed.
  bool Remove(uint32_t id);

  bool Contains(uint32_t id) const { return cells_of_.contains(id); }
  size_t num_submaps() const { return cells_of_.size(); }
  size_t num_cells() const { return ids_in_.size(); }

  // Submaps whose cells contain p_O / touch the closed box; sorted, unique.
  std::vector<uint32_t> SubmapsAt(const Eigen::Vector3d& p_O) const;
  std::vector<uint32_t> SubmapsInBox(const Eigen::AlignedBox3d& box_O) const;
  // The union over several boxes, each cell visited once.
  std::vector<uint32_t> SubmapsInBoxes(std::span<const Eigen::AlignedBox3d> boxes_O) const;
  // Other submaps sharing at least one cell with `id` (registration candidates); sorted, unique.
  // Aborts if the id is not indexed.
  std::vector<uint32_t> OverlapCandidates(uint32_t id) const;
  // The cells of an indexed submap, IndexLess order. Aborts if the id is not indexed.
  const std::vector<CellIndex>& CellsOf(uint32_t id) const;

  CellIndex CellOf(const Eigen::Vector3d& p_O) const;
  double cell_size() const { return cell_size_; }

 private:
  // Cells touched by the closed box, appended (not deduplicated).
  void AppendCells(const Eigen::AlignedBox3d& box_O, std::vector<CellIndex>& cells) const;
  std::vector<uint32_t> IdsInCells(std::vector<CellIndex> cells) const;

  double cell_size_;
  // Each cell's ids, sorted; a cell is erased when its last id leaves.
  std::unordered_map<CellIndex, std::vector<uint32_t>, IndexHash> ids_in_;
  std::map<uint32_t, std::vector<CellIndex>> cells_of_;
};

}  // namespace glocal::voxel
