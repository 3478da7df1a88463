#pragma once

// The paper's two comparison methods for global frontiers (reference §7.3; not in the original's
// public code), for the ablation and the benchmark. Both answer FrontierTracker's question from
// the submaps' TSDFs at the given poses, from scratch on every call, with the same free
// threshold, minimum cluster size and clustering:
//
// Merged: fuse every submap into one TSDF in O (integer sums; each O voxel of a submap's blocks
//   reads the submap voxel its centre falls in), then search the whole fused volume for unknown
//   voxels 26-adjacent to free ones. O(total volume of the submaps).
// Submap (after Ho et al.): no fused map; every O voxel of every submap's blocks asks the
//   submaps the spatial index lists there for its state (each voxel's answer is memoized for the
//   call), then the same search. O(volume x submaps overlapping it): super-linear where a
//   mission revisits.
//
// Owners of the clusters are not computed (left empty).

#include <cstdint>
#include <map>

#include "glocal/common/transform.h"
#include "glocal/frontiers/frontier_tracker.h"
#include "glocal/voxel/spatial_index.h"
#include "glocal/voxel/submap.h"

namespace glocal::frontiers {

// Every pose must be given; `also_observed` may be null.
FrontierSet MergedFrontiers(const std::map<uint32_t, const voxel::Submap*>& submaps,
                            const std::map<uint32_t, Pose4Dof>& poses,
                            const FrontierTrackerConfig& config, const ObservedView* also_observed);

// `index` must hold the submaps at these poses.
FrontierSet SubmapFrontierSearch(const std::map<uint32_t, const voxel::Submap*>& submaps,
                                 const std::map<uint32_t, Pose4Dof>& poses,
                                 const voxel::SpatialIndex& index,
                                 const FrontierTrackerConfig& config,
                                 const ObservedView* also_observed);

}  // namespace glocal::frontiers
