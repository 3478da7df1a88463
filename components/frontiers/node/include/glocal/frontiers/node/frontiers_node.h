#pragma once

#include <memory>

#include "glocal/frontiers/frontier_tracker.h"
#include "glocal/frontiers/path_search.h"
#include "glocal/frontiers/path_service.h"
#include "glocal/frontiers/skeleton.h"
#include "glocal/transport/node.h"
#include "glocal/voxel/esdf.h"

namespace glocal::frontiers {

// The frontier service process.
struct FrontiersConfig {
  FrontierTrackerConfig tracker;
  // Each submap's ESDF (for its skeleton), computed once on arrival; conservative distances are
  // what the skeleton clears.
  voxel::EsdfConfig esdf{.max_distance_m = 3.0, .occupied_distance_m = 0.1, .conservative = true};
  SkeletonConfig skeleton;
  // Path requests: the search over the skeletons (its radius at most the skeletons').
  PathSearchConfig path;
  // Which reachable frontier a request is answered with (closest, or the first of a tour).
  FrontierChoiceConfig choice;
  // The frontier set is brought up to date and published this often (simulated time).
  double update_period_s = 1.0;

  template <class V>
  void VisitFields(V& v) {
    v("tracker", tracker, "the global frontier set");
    v("esdf", esdf, "each submap's ESDF, for its skeleton");
    v("skeleton", skeleton, "each submap's traversability skeleton");
    v("path", path, "the global path search answering path requests");
    v("choice", choice, "which reachable frontier a request is answered with");
    v("update_period_s", update_period_s, "the frontier set is updated and published this often");
  }
  void Validate(ConfigErrors& e) const;
};

// Finished submaps (header + blocks), versioned submap poses and the sliding window's TSDF in;
// every update_period_s the frontier set out, each frontier's centroid anchored to the lowest-id
// submap owning its candidates, stamped with the pose version it used. An empty set after a
// complete check means explored. Each submap's candidates, ESDF (kept as a one-byte clearance per
// voxel) and skeleton are computed once on arrival.
//
// Path requests (GlobalPathRequest) are answered in the step that takes them, after that step's
// frontier update, with a GlobalPathResponse of the same request_id: the shortest path over the
// skeletons to the closest reachable frontier or the first of a tour (FrontierChoiceConfig;
// frontier_id: its index in the newest published set), or to a given point, waypoints anchored
// to submaps; PATH_NO_FRONTIER_LEFT when the newest set is empty with submaps placed;
// PATH_UNREACHABLE with the search's reason; PATH_NO_START when no skeleton vertex near the start
// is reachable; PATH_REJECTED for a non-finite position.
Result<std::unique_ptr<transport::Node>> MakeFrontiersNode(const FrontiersConfig& config,
                                                           transport::NodeContext& context);

}  // namespace glocal::frontiers
