#pragma once

#include <memory>

#include "glocal/planning/planning.h"
#include "glocal/transport/node.h"

namespace glocal::planning {

// The planning process's DDS adapter: `explore` (see explore_node.h) or `route` (odometry and
// the simulator's route in, set-points and the planner status out).
Result<std::unique_ptr<transport::Node>> MakePlanningNode(const PlanningConfig& config,
                                                          transport::NodeContext& context);

}  // namespace glocal::planning
