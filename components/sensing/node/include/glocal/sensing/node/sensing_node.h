#pragma once

#include <memory>

#include "glocal/sensing/simulator.h"
#include "glocal/transport/node.h"

namespace glocal::sensing {

// The simulator process's DDS adapter: set-points in; odometry, lidar scans, collisions, loop
// closures and the route out; ground truth to the evaluation only.
Result<std::unique_ptr<transport::Node>> MakeSensingNode(const SensingConfig& config,
                                                         transport::NodeContext& context);

}  // namespace glocal::sensing
