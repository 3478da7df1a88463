#include "glocal/common/transform.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace glocal {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTolerance = 1e-12;

// Rotation with roll about x, then pitch about y, then yaw about z (ZYX).
Quaternion RollPitchYaw(double roll, double pitch, double yaw) {
  return YawRotation(yaw) * Quaternion(Eigen::AngleAxisd(pitch, Vector3::UnitY())) *
         Quaternion(Eigen::AngleAxisd(roll, Vector3::UnitX()));
}

TEST(WrapAngleTest, KeepsValuesInRange) {
  EXPECT_DOUBLE_EQ(WrapAngle(0.0), 0.0);
  EXPECT_DOUBLE_EQ(WrapAngle(1.0), 1.0);
  EXPECT_DOUBLE_EQ(WrapAngle(-1.0), -1.0);
  EXPECT_DOUBLE_EQ(WrapAngle(kPi - 1e-9), kPi - 1e-9);
}

TEST(WrapAngleTest, HalfOpenIntervalMapsPiToMinusPi) {
  EXPECT_DOUBLE_EQ(WrapAngle(kPi), -kPi);
  EXPECT_DOUBLE_EQ(WrapAngle(-kPi), -kPi);
  EXPECT_DOUBLE_EQ(WrapAngle(3 * kPi), -kPi);
}

TEST(WrapAngleTest, WrapsMultiplesOfTwoPi) {
  EXPECT_NEAR(WrapAngle(2 * kPi), 0.0, kTolerance);
  EXPECT_NEAR(WrapAngle(-2 * kPi), 0.0, kTolerance);
  EXPECT_NEAR(WrapAngle(1.5 * kPi), -0.5 * kPi, kTolerance);
  EXPECT_NEAR(WrapAngle(-1.5 * kPi), 0.5 * kPi, kTolerance);
  EXPECT_NEAR(WrapAngle(0.25 + 20 * kPi), 0.25, 1e-9);
  EXPECT_NEAR(WrapAngle(0.25 - 20 * kPi), 0.25, 1e-9);
}

TEST(WrapAngleTest, LargeAnglesStayInRangeAndKeepDirection) {
  for (double a : {100.0, -100.0, 12345.678, -9876.5}) {
    const double w = WrapAngle(a);
    EXPECT_GE(w, -kPi) << a;
    EXPECT_LT(w, kPi) << a;
    EXPECT_NEAR(std::cos(w), std::cos(a), 1e-9) << a;
    EXPECT_NEAR(std::sin(w), std::sin(a), 1e-9) << a;
  }
}

TEST(TransformTest, MakeTransformNormalizesRotation) {
  const Transform t = MakeTransform(Vector3(1, 2, 3), Quaternion(2.0, 0.0, 0.0, 0.0));
  EXPECT_TRUE(t.linear().isApprox(Eigen::Matrix3d::Identity(), kTolerance));
  EXPECT_TRUE(t.translation().isApprox(Vector3(1, 2, 3)));
}

TEST(TransformTest, YawOfYawRotation) {
  EXPECT_NEAR(YawOf(YawRotation(0.7)), 0.7, kTolerance);
  EXPECT_NEAR(YawOf(YawRotation(-2.0)), -2.0, kTolerance);
  EXPECT_NEAR(YawOf(YawRotation(0.3 + 2 * kPi)), 0.3, 1e-9);
  EXPECT_NEAR(YawOf(RollPitchYaw(0.3, -0.2, 1.1)), 1.1, kTolerance);
}

TEST(Pose4DofTest, ConstructorWrapsYaw) {
  const Pose4Dof p(Vector3(1, 2, 3), 2 * kPi + 0.5);
  EXPECT_NEAR(p.yaw(), 0.5, kTolerance);
  EXPECT_TRUE(p.position().isApprox(Vector3(1, 2, 3)));
  EXPECT_TRUE(Pose4Dof().IsApprox(Pose4Dof(Vector3::Zero(), 0.0)));
}

TEST(Pose4DofTest, Composition) {
  const Pose4Dof a(Vector3(1, 0, 0), kPi / 2);
  const Pose4Dof b(Vector3(1, 0, 0.5), kPi / 2);
  const Pose4Dof ab = a * b;
  // b's x offset turns into +y under a's quarter turn; yaws add to pi.
  EXPECT_TRUE(ab.position().isApprox(Vector3(1, 1, 0.5), kTolerance));
  EXPECT_TRUE(ab.IsApprox(Pose4Dof(Vector3(1, 1, 0.5), kPi)));
  EXPECT_FALSE(ab.IsApprox(Pose4Dof(Vector3(1, 1, 0.5), 0.0)));
}

TEST(Pose4DofTest, CompositionAgreesWithTransforms) {
  const Pose4Dof a(Vector3(0.5, -2, 1), 2.5);
  const Pose4Dof b(Vector3(-1, 3, 0.25), -1.7);
  const Transform expected = a.ToTransform() * b.ToTransform();
  EXPECT_TRUE((a * b).ToTransform().isApprox(expected, kTolerance));
  EXPECT_TRUE((a * b).IsApprox(Pose4Dof::FromTransform(expected)));
}

TEST(Pose4DofTest, InverseComposesToIdentity) {
  const Pose4Dof p(Vector3(3, -1, 2), 2.9);
  EXPECT_TRUE((p * p.Inverse()).IsApprox(Pose4Dof()));
  EXPECT_TRUE((p.Inverse() * p).IsApprox(Pose4Dof()));
  EXPECT_TRUE(p.Inverse().ToTransform().isApprox(p.ToTransform().inverse(), kTolerance));
  EXPECT_TRUE(p.Inverse().Inverse().IsApprox(p));
}

TEST(Pose4DofTest, FromTransformDropsRollAndPitch) {
  const Transform t = MakeTransform(Vector3(4, 5, 6), RollPitchYaw(0.4, -0.3, 1.2));
  const Pose4Dof p = Pose4Dof::FromTransform(t);
  EXPECT_TRUE(p.position().isApprox(Vector3(4, 5, 6)));
  EXPECT_NEAR(p.yaw(), 1.2, kTolerance);
  // The result is gravity aligned: its z axis is the world z axis.
  EXPECT_TRUE((p.ToTransform().linear() * Vector3::UnitZ()).isApprox(Vector3::UnitZ()));
}

TEST(Pose4DofTest, FromTransformOfToTransformIsIdentity) {
  const Pose4Dof p(Vector3(-7, 0.5, 1), -3.0);
  EXPECT_TRUE(Pose4Dof::FromTransform(p.ToTransform()).IsApprox(p));
}

TEST(Pose4DofTest, PointTransformAgreesWithToTransform) {
  const Pose4Dof p(Vector3(1, 2, 3), 0.9);
  for (const Vector3& point : {Vector3(0, 0, 0), Vector3(1, 0, 0), Vector3(-2, 5, 0.5)}) {
    EXPECT_TRUE((p * point).isApprox(p.ToTransform() * point, kTolerance)) << point.transpose();
  }
  EXPECT_TRUE((Pose4Dof(Vector3(1, 0, 0), kPi / 2) * Vector3(1, 0, 0))
                  .isApprox(Vector3(1, 1, 0), kTolerance));
}

TEST(Pose4DofTest, IsApproxComparesYawAcrossTheWrap) {
  const Pose4Dof a(Vector3::Zero(), kPi - 1e-12);
  const Pose4Dof b(Vector3::Zero(), -kPi + 1e-12);
  EXPECT_TRUE(a.IsApprox(b, 1e-9));
  EXPECT_FALSE(a.IsApprox(Pose4Dof(Vector3(0, 0, 1e-6), kPi), 1e-9));
}

TEST(InterpolateTest, EndpointsAndMidpoint) {
  const Transform a = MakeTransform(Vector3(0, 0, 0), YawRotation(0.0));
  const Transform b = MakeTransform(Vector3(2, -4, 6), YawRotation(1.0));
  EXPECT_TRUE(Interpolate(a, b, 0.0).isApprox(a, kTolerance));
  EXPECT_TRUE(Interpolate(a, b, 1.0).isApprox(b, kTolerance));
  const Transform mid = Interpolate(a, b, 0.5);
  EXPECT_TRUE(mid.translation().isApprox(Vector3(1, -2, 3), kTolerance));
  EXPECT_NEAR(YawOf(Quaternion(mid.rotation())), 0.5, kTolerance);
}

TEST(InterpolateTest, RotationFollowsTheShortArc) {
  const Transform a = MakeTransform(Vector3::Zero(), YawRotation(kPi - 0.1));
  const Transform b = MakeTransform(Vector3::Zero(), YawRotation(-kPi + 0.1));
  const Transform mid = Interpolate(a, b, 0.5);
  // Through pi, not through zero.
  EXPECT_NEAR(std::abs(YawOf(Quaternion(mid.rotation()))), kPi, 1e-9);
}

}  // namespace
}  // namespace glocal
