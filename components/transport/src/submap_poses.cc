#include "glocal/transport/submap_poses.h"

#include <cmath>
#include <string>

#include "glocal/transport/convert.h"
#include "glocal/transport/topics.h"

namespace glocal::transport {

namespace {

Status ValidPoses(const glocal_msgs::submaps::SubmapPoses& m) {
  for (const auto& p : m.poses()) {
    const Pose4Dof pose = FromWire(p.T_O_M());
    if (!pose.position().allFinite() || !std::isfinite(pose.yaw())) {
      return Error{"submap " + std::to_string(p.submap_id()) + " has a non-finite pose"};
    }
  }
  return Status::Ok();
}

}  // namespace

Result<std::unique_ptr<SubmapPosesReader>> SubscribeSubmapPoses(Participant& participant) {
  SubscriberOptions<glocal_msgs::submaps::SubmapPosesPubSubType> options;
  options.endpoint.profile = "glocal_state";
  options.endpoint.depth = 1;
  options.queue_capacity = 4;
  options.validate = ValidPoses;
  return SubmapPosesReader::Create(participant, topics::kSubmapPoses, options);
}

std::map<uint32_t, Pose4Dof> PosesFromWire(const glocal_msgs::submaps::SubmapPoses& m) {
  std::map<uint32_t, Pose4Dof> out;
  for (const auto& p : m.poses()) out[p.submap_id()] = FromWire(p.T_O_M());
  return out;
}

}  // namespace glocal::transport
