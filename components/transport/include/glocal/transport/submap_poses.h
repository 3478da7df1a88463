#pragma once

// The global map's versioned submap poses (glocal/submaps/poses) as their consumers (frontier
// service, planner) read them: the latest value, a message with a non-finite pose dropped and
// counted by the subscriber.

#include <cstdint>
#include <map>
#include <memory>

#include "glocal/common/result.h"
#include "glocal/common/transform.h"
#include "glocal/transport/participant.h"
#include "glocal/transport/subscriber.h"
#include "glocal_msgs/submapsPubSubTypes.h"

namespace glocal::transport {

using SubmapPosesReader = Subscriber<glocal_msgs::submaps::SubmapPosesPubSubType>;

Result<std::unique_ptr<SubmapPosesReader>> SubscribeSubmapPoses(Participant& participant);

// T_O_M by submap id.
std::map<uint32_t, Pose4Dof> PosesFromWire(const glocal_msgs::submaps::SubmapPoses& m);

}  // namespace glocal::transport
