#include "glocal/transport/convert.h"

namespace glocal::transport {

glocal_msgs::common::Pose3 ToWire(const Transform& t) {
  glocal_msgs::common::Pose3 w;
  const Quaternion q(t.rotation());
  w.position().x(t.translation().x());
  w.position().y(t.translation().y());
  w.position().z(t.translation().z());
  w.orientation().w(q.w());
  w.orientation().x(q.x());
  w.orientation().y(q.y());
  w.orientation().z(q.z());
  return w;
}

Transform FromWire(const glocal_msgs::common::Pose3& w) {
  return MakeTransform(Vector3(w.position().x(), w.position().y(), w.position().z()),
                       Quaternion(w.orientation().w(), w.orientation().x(), w.orientation().y(),
                                  w.orientation().z()));
}

glocal_msgs::common::Pose4Dof ToWire(const Pose4Dof& p) {
  glocal_msgs::common::Pose4Dof w;
  w.x(p.position().x());
  w.y(p.position().y());
  w.z(p.position().z());
  w.yaw(p.yaw());
  return w;
}

Pose4Dof FromWire(const glocal_msgs::common::Pose4Dof& w) {
  return Pose4Dof(Vector3(w.x(), w.y(), w.z()), w.yaw());
}

geometry_msgs::msg::dds_::Pose_ ToRosPose(const Transform& t) {
  geometry_msgs::msg::dds_::Pose_ w;
  const Quaternion q(t.rotation());
  w.position().x(t.translation().x());
  w.position().y(t.translation().y());
  w.position().z(t.translation().z());
  w.orientation().x(q.x());
  w.orientation().y(q.y());
  w.orientation().z(q.z());
  w.orientation().w(q.w());
  return w;
}

Transform FromWire(const geometry_msgs::msg::dds_::Pose_& w) {
  return MakeTransform(Vector3(w.position().x(), w.position().y(), w.position().z()),
                       Quaternion(w.orientation().w(), w.orientation().x(), w.orientation().y(),
                                  w.orientation().z()));
}

}  // namespace glocal::transport
