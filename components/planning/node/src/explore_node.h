#pragma once

#include <memory>

#include "glocal/planning/planning.h"
#include "glocal/transport/node.h"

namespace glocal::planning {

// `planner: explore`: odometry, the sliding window's ESDF, the local area, the submap poses and
// the frontier service's path answers in; set-points, path requests and the planner status out.
// Every step feeds the Explorer; the run ends when exploration finished (if end_run_when_done).
Result<std::unique_ptr<transport::Node>> MakeExploreNode(const PlanningConfig& config,
                                                         transport::NodeContext& context);

}  // namespace glocal::planning
