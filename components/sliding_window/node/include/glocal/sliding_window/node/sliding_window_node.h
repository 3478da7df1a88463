#pragma once

#include <memory>

#include "glocal/sliding_window/sliding_window.h"
#include "glocal/transport/node.h"

namespace glocal::sliding_window {

// The sliding window process's DDS adapter: lidar scans in (zero-copy); the window's TSDF and
// ESDF block updates (zero-copy, a full snapshot whenever a reader matches), finished submaps
// and their blocks out.
Result<std::unique_ptr<transport::Node>> MakeSlidingWindowNode(const SlidingWindowConfig& config,
                                                               transport::NodeContext& context);

}  // namespace glocal::sliding_window
