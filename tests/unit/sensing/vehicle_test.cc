#include "glocal/sensing/vehicle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "glocal/common/random.h"

namespace glocal::sensing {
namespace {

constexpr double kDt = 0.01;
constexpr double kSlack = 1e-9;

// Steps the vehicle and checks every limit at every step; returns the number of steps until
// it is at rest on its target (or max_steps).
struct LimitChecker {
  const Vehicle& vehicle;
  double speed_limit;
  Vector3 last_velocity = vehicle.velocity_W();
  double last_yaw_rate = vehicle.yaw_rate();
  double max_speed_seen = 0.0;

  void Check() {
    const VehicleConfig& c = vehicle.config();
    const Vector3 v = vehicle.velocity_W();
    ASSERT_LE(v.norm(), speed_limit + kSlack);
    ASSERT_LE((v - last_velocity).norm(), c.max_acceleration_mps2 * kDt + kSlack);
    ASSERT_LE(std::abs(vehicle.yaw_rate()), c.max_yaw_rate_radps + kSlack);
    ASSERT_LE(std::abs(vehicle.yaw_rate() - last_yaw_rate),
              c.max_yaw_acceleration_radps2 * kDt + kSlack);
    max_speed_seen = std::max(max_speed_seen, v.norm());
    last_velocity = v;
    last_yaw_rate = vehicle.yaw_rate();
  }
};

TEST(VehicleTest, StraightFlightRespectsLimitsAndStopsOnTarget) {
  const VehicleConfig config;
  const Pose4Dof start(Vector3(1.0, 2.0, 0.5), 0.3);
  const Pose4Dof target(Vector3(9.0, -4.0, 1.5), -1.2);
  Vehicle vehicle(config, start);
  EXPECT_TRUE(vehicle.AtTarget());
  vehicle.SetTarget(target, 0.0);
  EXPECT_EQ(vehicle.speed_limit_mps(), config.max_speed_mps);
  LimitChecker checker{vehicle, config.max_speed_mps};
  const Vector3 path = target.position() - start.position();
  const double length = path.norm();  // 10.05 m
  double last_progress = 0.0;
  double last_yaw_error = std::abs(WrapAngle(target.yaw() - start.yaw()));
  int steps = 0;
  for (; steps < 3000 && !vehicle.AtTarget(); ++steps) {
    vehicle.Step(kDt);
    checker.Check();
    if (testing::Test::HasFatalFailure()) return;
    const Vector3 offset = vehicle.pose_W().position() - start.position();
    const double progress = offset.dot(path) / length;
    // Straight: no sideways drift; monotone: never past the target, never back.
    ASSERT_LT((offset - progress * path / length).norm(), 1e-9);
    ASSERT_GE(progress, last_progress - 1e-12);
    ASSERT_LE(progress, length + 1e-12);
    const double yaw_error = std::abs(WrapAngle(target.yaw() - vehicle.pose_W().yaw()));
    ASSERT_LE(yaw_error, last_yaw_error + 1e-12);  // the yaw does not overshoot either
    last_progress = progress;
    last_yaw_error = yaw_error;
  }
  ASSERT_TRUE(vehicle.AtTarget());
  EXPECT_TRUE(vehicle.pose_W().IsApprox(target, 0.0));
  EXPECT_NEAR(checker.max_speed_seen, config.max_speed_mps, 1e-12);
  // Accelerate for 1 s, cruise, brake for 1 s: about length / v + v / a = 11.05 s.
  EXPECT_GT(steps * kDt, 11.0);
  EXPECT_LT(steps * kDt, 11.3);
  // Holds: more steps change nothing.
  for (int i = 0; i < 100; ++i) vehicle.Step(kDt);
  EXPECT_TRUE(vehicle.AtTarget());
  EXPECT_TRUE(vehicle.pose_W().IsApprox(target, 0.0));
}

TEST(VehicleTest, YawTurnsTheShortestWayAcrossPi) {
  const VehicleConfig config;
  Vehicle vehicle(config, Pose4Dof(Vector3::Zero(), 3.0));
  vehicle.SetTarget(Pose4Dof(Vector3::Zero(), -3.0), 0.0);  // +0.28 rad through pi
  LimitChecker checker{vehicle, config.max_speed_mps};
  int steps = 0;
  for (; steps < 1000 && !vehicle.AtTarget(); ++steps) {
    vehicle.Step(kDt);
    checker.Check();
    ASSERT_GE(vehicle.yaw_rate(), 0.0);
    ASSERT_TRUE(vehicle.velocity_W().isZero(0.0));
  }
  EXPECT_TRUE(vehicle.AtTarget());
  EXPECT_DOUBLE_EQ(vehicle.pose_W().yaw(), -3.0);
  // 0.28 rad at 1.6 rad/s^2 without reaching the rate limit: 2 * sqrt(0.28 / 1.6) = 0.84 s.
  EXPECT_NEAR(steps * kDt, 2.0 * std::sqrt((2 * std::numbers::pi - 6.0) / 1.6), 0.05);
}

TEST(VehicleTest, SpeedCommandIsCappedAtTheConfig) {
  const VehicleConfig config;
  Vehicle vehicle(config, Pose4Dof(Vector3::Zero(), 0.0));
  vehicle.SetTarget(Pose4Dof(Vector3(20, 0, 0), 0.0), 0.4);
  EXPECT_EQ(vehicle.speed_limit_mps(), 0.4);
  LimitChecker slow{vehicle, 0.4};
  for (int i = 0; i < 500; ++i) {
    vehicle.Step(kDt);
    slow.Check();
  }
  EXPECT_NEAR(slow.max_speed_seen, 0.4, 1e-12);
  vehicle.SetTarget(Pose4Dof(Vector3(20, 0, 0), 0.0), 5.0);
  EXPECT_EQ(vehicle.speed_limit_mps(), config.max_speed_mps);
}

TEST(VehicleTest, HoldBrakesAndStays) {
  const VehicleConfig config;
  Vehicle vehicle(config, Pose4Dof(Vector3::Zero(), 0.0));
  vehicle.SetTarget(Pose4Dof(Vector3(30, 10, 0), 3.0), 0.0);
  for (int i = 0; i < 300; ++i) vehicle.Step(kDt);
  const Vector3 direction = vehicle.velocity_W().normalized();
  ASSERT_GT(vehicle.velocity_W().norm(), 0.99);
  ASSERT_GT(std::abs(vehicle.yaw_rate()), 0.1);
  const Vector3 at_hold = vehicle.pose_W().position();
  vehicle.Hold();
  LimitChecker checker{vehicle, config.max_speed_mps};
  int steps = 0;
  for (; steps < 1000 && !vehicle.AtTarget(); ++steps) {
    vehicle.Step(kDt);
    checker.Check();
    // Braking only: along the motion, no turning back.
    ASSERT_GE(vehicle.velocity_W().dot(direction), 0.0);
  }
  ASSERT_TRUE(vehicle.AtTarget());
  EXPECT_NEAR(steps * kDt, 1.0, 0.03);  // 1 m/s at 1 m/s^2
  EXPECT_NEAR((vehicle.pose_W().position() - at_hold).norm(), 0.5, 0.01);
  const Pose4Dof held = vehicle.pose_W();
  for (int i = 0; i < 200; ++i) vehicle.Step(kDt);
  EXPECT_TRUE(vehicle.pose_W().IsApprox(held, 0.0));
}

TEST(VehicleTest, WaypointRouteRespectsLimitsAndIsDeterministic) {
  const VehicleConfig config;
  Rng rng(4, "test/vehicle");
  std::vector<Pose4Dof> route;
  for (int i = 0; i < 12; ++i) {
    route.emplace_back(Vector3(rng.Uniform(-10, 10), rng.Uniform(-10, 10), rng.Uniform(-1, 1)),
                       rng.Uniform(-3, 3));
  }
  const auto fly = [&](std::vector<Pose4Dof>* trace) {
    Vehicle vehicle(config, Pose4Dof(Vector3::Zero(), 0.0));
    LimitChecker checker{vehicle, config.max_speed_mps};
    for (size_t w = 0; w < route.size(); ++w) {
      vehicle.SetTarget(route[w], 0.0);
      // Move on before arriving for half of them: the next target starts from speed.
      const int budget = w % 2 == 0 ? 100000 : 400;
      for (int i = 0; i < budget && !vehicle.AtTarget(); ++i) {
        vehicle.Step(kDt);
        checker.Check();
        if (testing::Test::HasFatalFailure()) return;
        trace->push_back(vehicle.pose_W());
      }
    }
  };
  std::vector<Pose4Dof> a;
  std::vector<Pose4Dof> b;
  fly(&a);
  fly(&b);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) ASSERT_TRUE(a[i].IsApprox(b[i], 0.0)) << i;
}

TEST(VehicleTest, BodyVelocityIsInTheHeadingFrame) {
  Vehicle vehicle(VehicleConfig{}, Pose4Dof(Vector3::Zero(), std::numbers::pi / 2));
  vehicle.SetTarget(Pose4Dof(Vector3(0, 10, 0), std::numbers::pi / 2), 0.0);
  for (int i = 0; i < 200; ++i) vehicle.Step(kDt);
  EXPECT_GT(vehicle.velocity_W().y(), 0.99);
  EXPECT_NEAR(vehicle.velocity_B().x(), vehicle.velocity_W().y(), 1e-12);  // forward
  EXPECT_NEAR(vehicle.velocity_B().y(), 0.0, 1e-12);
}

TEST(VehicleTest, ConfigValidation) {
  EXPECT_TRUE(ValidateConfig(VehicleConfig{}).ok());
  VehicleConfig bad;
  bad.max_speed_mps = 0.0;
  bad.max_acceleration_mps2 = -1.0;
  bad.max_yaw_rate_radps = 0.0;
  bad.max_yaw_acceleration_radps2 = 0.0;
  bad.rate_hz = 0.0;
  bad.radius_m = -0.3;
  const ConfigErrors errors = ValidateConfig(bad, "vehicle");
  EXPECT_EQ(errors.errors().size(), 6u) << errors.ToString();
  EXPECT_NE(errors.ToString().find("vehicle.radius_m: -0.3: must be > 0"), std::string::npos);
}

}  // namespace
}  // namespace glocal::sensing
