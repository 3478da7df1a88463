#pragma once

// The local area (paper §"Local Area"; reference §4.2): one TSDF layer in the odometry frame O
// that merges every finished submap overlapping the sliding window, so the planner's gain and
// "observed" questions near the robot cost one voxel lookup instead of one per submap.
//
// Merging is exact: a local-area voxel with centre c_O receives, from each merged submap, the
// integer sums of the submap voxel containing c_O mapped into M (nearest neighbour, see
// OdomToSubmap), if that voxel is observed. De-integration subtracts the very same sums (the
// pose each submap was merged with is remembered), so any sequence of merges, removals and
// re-merges at moved poses leaves the layer equal, bit for bit, to merging the current set once.
// Unlike the original's float averages nothing drifts, and blocks that return to unobserved
// are freed at once (no pruning timer).
//
// Update cost follows the submaps near the window, not the mission: the overlap set comes from
// the spatial index, and only submaps entering, leaving or moving are touched.

#include <cstdint>
#include <map>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "glocal/common/config.h"
#include "glocal/common/result.h"
#include "glocal/common/transform.h"
#include "glocal/submaps/submap_data.h"
#include "glocal/submaps/submap_query.h"
#include "glocal/voxel/grid.h"
#include "glocal/voxel/spatial_index.h"
#include "glocal/voxel/voxels.h"

namespace glocal::submaps {

struct LocalAreaConfig {
  // A merged submap whose pose moved by more than this is re-merged at its new pose.
  double reintegrate_translation_m = 0.2;
  double reintegrate_rotation_deg = 3.0;
  // Submaps are merged if the index lists them within this distance of a window block (0: the
  // cells the window's blocks touch, as in the original).
  double window_margin_m = 0.0;
  // Occupied at or below this merged TSDF distance (one voxel in the original).
  double occupied_distance_m = 0.2;
  // Local-area blocks are split over threads, each block owned by one thread: the layer does
  // not depend on it.
  int32_t threads = 2;

  template <class V>
  void VisitFields(V& v) {
    v("reintegrate_translation_m", reintegrate_translation_m,
      "re-merge a submap whose position moved by more than this");
    v("reintegrate_rotation_deg", reintegrate_rotation_deg,
      "re-merge a submap whose yaw moved by more than this");
    v("window_margin_m", window_margin_m,
      "merge submaps within this distance of the sliding window's blocks");
    v("occupied_distance_m", occupied_distance_m,
      "a voxel is occupied at or below this TSDF distance, free above");
    v("threads", threads, "threads merging submaps (results do not depend on it)");
  }
  void Validate(ConfigErrors& e) const;
};

// What one Update changed. Ids ascending; blocks in IndexLess order. changed_blocks: blocks
// that exist after the update and were written; removed_blocks: blocks that existed before and
// were freed. The node republishes exactly these.
struct LocalAreaUpdate {
  std::vector<uint32_t> integrated;
  std::vector<uint32_t> deintegrated;
  std::vector<uint32_t> reintegrated;
  std::vector<voxel::BlockIndex> changed_blocks;
  std::vector<voxel::BlockIndex> removed_blocks;
};

class LocalArea : public LocalMapView {
 public:
  // layer: the submaps' LayerConfig. Both configs must be valid (aborts otherwise).
  LocalArea(const voxel::LayerConfig& layer, const LocalAreaConfig& config);

  // Brings the layer to the submaps that the index lists around window_blocks_O (the sliding
  // window's allocated blocks, in O, same grid): merges new ones at poses[id], removes those
  // that left (at the pose they were merged with), re-merges those that moved beyond the
  // thresholds. Fails, changing nothing, if a submap to merge has no pose or no submap, a
  // submap has another layer config, or a submap to remove can no longer be looked up.
  Result<LocalAreaUpdate> Update(std::span<const voxel::BlockIndex> window_blocks_O,
                                 const std::map<uint32_t, Pose4Dof>& poses,
                                 const SubmapLookup& submaps, const voxel::SpatialIndex& index);
  Result<LocalAreaUpdate> Update(std::span<const voxel::BlockIndex> window_blocks_O,
                                 const std::map<uint32_t, Pose4Dof>& poses,
                                 const std::map<uint32_t, ProcessedSubmap>& submaps,
                                 const voxel::SpatialIndex& index);

  // The submaps Update would merge for this window (sorted ids).
  std::vector<uint32_t> OverlapSet(std::span<const voxel::BlockIndex> window_blocks_O,
                                   const voxel::SpatialIndex& index) const;

  const voxel::TsdfLayer& layer() const { return layer_; }
  // Merged submaps and the pose each was merged with.
  const std::map<uint32_t, Pose4Dof>& merged_poses() const { return merged_; }

  voxel::VoxelState StateAt(const Eigen::Vector3d& p_O) const override;
  bool Observed(const Eigen::Vector3d& p_O) const override;

 private:
  // Adds (sign +1) or subtracts (sign -1) a submap's contributions at pose T_O_M.
  struct Op {
    uint32_t id;
    Pose4Dof T_O_M;
    const ProcessedSubmap* submap;
    int sign;
  };
  // Applies the ops in their order and records the blocks they changed or freed.
  void Apply(const std::vector<Op>& ops, LocalAreaUpdate& update);
  bool Moved(const Pose4Dof& from, const Pose4Dof& to) const;

  LocalAreaConfig config_;
  voxel::TsdfLayer layer_;
  std::map<uint32_t, Pose4Dof> merged_;
};

}  // namespace glocal::submaps
