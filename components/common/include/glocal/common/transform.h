#pragma once

#include <numbers>

#include <Eigen/Geometry>

namespace glocal {

// T_A_B maps points from frame B to frame A: p_A = T_A_B * p_B.
using Transform = Eigen::Isometry3d;
using Vector3 = Eigen::Vector3d;
using Quaternion = Eigen::Quaterniond;

inline constexpr double kDegToRad = std::numbers::pi / 180.0;

// Wraps an angle to [-pi, pi).
double WrapAngle(double angle_rad);

// Builds a rigid transform; the quaternion is normalized.
Transform MakeTransform(const Vector3& translation, const Quaternion& rotation);

// Rotation about +z by yaw.
Quaternion YawRotation(double yaw_rad);

// Yaw of a rotation: the heading of its x axis projected on the horizontal plane.
double YawOf(const Quaternion& rotation);

// Interpolates rigid transforms: linear in translation, slerp in rotation, t in [0, 1].
Transform Interpolate(const Transform& a, const Transform& b, double t);

// A gravity-aligned pose: position and yaw about the world z axis (submap poses, set-points).
// The group of such poses is closed under composition and inversion.
class Pose4Dof {
 public:
  Pose4Dof() = default;
  Pose4Dof(const Vector3& position, double yaw_rad);

  // Drops roll and pitch, keeps position and yaw.
  static Pose4Dof FromTransform(const Transform& transform);
  Transform ToTransform() const;

  const Vector3& position() const { return position_; }
  double yaw() const { return yaw_; }

  Pose4Dof operator*(const Pose4Dof& other) const;
  Vector3 operator*(const Vector3& point) const;
  Pose4Dof Inverse() const;

  bool IsApprox(const Pose4Dof& other, double tolerance = 1e-9) const;

 private:
  Vector3 position_ = Vector3::Zero();
  double yaw_ = 0.0;  // wrapped to [-pi, pi)
};

}  // namespace glocal
