#pragma once

// Conversions between core types and wire types, at the DDS edge only.

#include <cstdint>

#include "glocal/common/time.h"
#include "glocal/common/transform.h"
#include "glocal_msgs/common.h"
#include "ros/builtin_interfaces.h"
#include "ros/geometry_msgs.h"

namespace glocal::transport {

inline glocal_msgs::common::Time ToWire(SimTime t) {
  glocal_msgs::common::Time w;
  w.nanoseconds(t.nanoseconds());
  return w;
}
inline SimTime FromWire(const glocal_msgs::common::Time& w) {
  return SimTime::FromNanoseconds(w.nanoseconds());
}

inline builtin_interfaces::msg::dds_::Time_ ToRosTime(SimTime t) {
  builtin_interfaces::msg::dds_::Time_ w;
  const int64_t ns = t.nanoseconds();
  int64_t sec = ns / 1000000000;
  int64_t rem = ns % 1000000000;
  if (rem < 0) {
    rem += 1000000000;
    --sec;
  }
  w.sec(static_cast<int32_t>(sec));
  w.nanosec(static_cast<uint32_t>(rem));
  return w;
}
inline SimTime FromWire(const builtin_interfaces::msg::dds_::Time_& w) {
  return SimTime::FromNanoseconds(static_cast<int64_t>(w.sec()) * 1000000000 + w.nanosec());
}

glocal_msgs::common::Pose3 ToWire(const Transform& t);
Transform FromWire(const glocal_msgs::common::Pose3& w);
glocal_msgs::common::Pose4Dof ToWire(const Pose4Dof& p);
Pose4Dof FromWire(const glocal_msgs::common::Pose4Dof& w);
geometry_msgs::msg::dds_::Pose_ ToRosPose(const Transform& t);
Transform FromWire(const geometry_msgs::msg::dds_::Pose_& w);

// The time a message is stamped with: the lockstep barrier delivers a message to a step only
// if it was stamped before the step's time.
template <class M>
SimTime StampOf(const M& message) {
  return FromWire(message.header().stamp());
}

template <class M>
concept Stamped = requires(const M& m) { FromWire(m.header().stamp()); };

}  // namespace glocal::transport
