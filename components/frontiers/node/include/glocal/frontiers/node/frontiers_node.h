#pragma once

#include <memory>

#include "glocal/frontiers/frontier_tracker.h"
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
  // The frontier set is brought up to date and published this often (simulated time).
  double update_period_s = 1.0;

  template <class V>
  void VisitFields(V& v) {
    v("tracker", tracker, "the global frontier set");
    v("esdf", esdf, "each submap's ESDF, for its skeleton");
    v("skeleton", skeleton, "each submap's traversability skeleton");
    v("update_period_s", update_period_s, "the frontier set is updated and published this often");
  }
  void Validate(ConfigErrors& e) const;
};

// Finished submaps (header + blocks), versioned submap poses and the sliding window's TSDF in;
// every update_period_s the frontier set out, each frontier's centroid anchored to the lowest-id
// submap owning its candidates, stamped with the pose version it used. An empty set after a
// complete check means explored. Each submap's candidates, ESDF and skeleton are computed once on
// arrival.
Result<std::unique_ptr<transport::Node>> MakeFrontiersNode(const FrontiersConfig& config,
                                                           transport::NodeContext& context);

}  // namespace glocal::frontiers
