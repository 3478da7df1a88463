#pragma once

#include <memory>

#include "glocal/frontiers/frontier_service.h"
#include "glocal/transport/node.h"

namespace glocal::frontiers {

// The FrontierService as a process. Finished submaps (header + blocks), versioned submap poses
// and the sliding window's TSDF in; every update_period_s the frontier set out, each frontier's
// centroid anchored to the lowest-id submap owning its candidates, stamped with the pose version
// it used. An empty set after a complete check means explored.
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
