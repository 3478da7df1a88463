#include "glocal/common/transform.h"

#include <cmath>
#include <numbers>

namespace glocal {

double WrapAngle(double angle_rad) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double wrapped = std::fmod(angle_rad + std::numbers::pi, kTwoPi);
  if (wrapped < 0.0) wrapped += kTwoPi;
  return wrapped - std::numbers::pi;
}

Transform MakeTransform(const Vector3& translation, const Quaternion& rotation) {
  Transform t = Transform::Identity();
  t.linear() = rotation.normalized().toRotationMatrix();
  t.translation() = translation;
  return t;
}

Quaternion YawRotation(double yaw_rad) {
  return Quaternion(Eigen::AngleAxisd(yaw_rad, Vector3::UnitZ()));
}

double YawOf(const Quaternion& rotation) {
  const Vector3 x_axis = rotation.normalized() * Vector3::UnitX();
  return std::atan2(x_axis.y(), x_axis.x());
}

Transform Interpolate(const Transform& a, const Transform& b, double t) {
  const Quaternion qa(a.rotation());
  const Quaternion qb(b.rotation());
  return MakeTransform((1.0 - t) * a.translation() + t * b.translation(), qa.slerp(t, qb));
}

Pose4Dof::Pose4Dof(const Vector3& position, double yaw_rad)
    : position_(position), yaw_(WrapAngle(yaw_rad)) {}

Pose4Dof Pose4Dof::FromTransform(const Transform& transform) {
  return Pose4Dof(transform.translation(), YawOf(Quaternion(transform.rotation())));
}

Transform Pose4Dof::ToTransform() const { return MakeTransform(position_, YawRotation(yaw_)); }

Pose4Dof Pose4Dof::operator*(const Pose4Dof& other) const {
  return Pose4Dof(position_ + YawRotation(yaw_) * other.position_, yaw_ + other.yaw_);
}

Vector3 Pose4Dof::operator*(const Vector3& point) const {
  return position_ + YawRotation(yaw_) * point;
}

Pose4Dof Pose4Dof::Inverse() const {
  return Pose4Dof(-(YawRotation(-yaw_) * position_), -yaw_);
}

bool Pose4Dof::IsApprox(const Pose4Dof& other, double tolerance) const {
  return (position_ - other.position_).norm() <= tolerance &&
         std::abs(WrapAngle(yaw_ - other.yaw_)) <= tolerance;
}

}  // namespace glocal
