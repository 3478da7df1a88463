#include "glocal/sensing/drift.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "glocal/sensing/vehicle.h"

namespace glocal::sensing {
namespace {

constexpr double kDt = 0.01;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

DriftConfig Level(double xy, double z, double yaw, double redraw_period_s = 10.0) {
  DriftConfig c;
  c.level = "test";
  c.sigma_xy_mps = xy;
  c.sigma_z_mps = z;
  c.sigma_yaw_radps = yaw;
  c.redraw_period_s = redraw_period_s;
  return c;
}

TEST(OdometryDriftTest, ZeroDriftIsExactlyIdentity) {
  OdometryDrift drift(DriftConfig{}, 1);
  Pose4Dof pose(Vector3(3.0, -7.0, 1.0), 0.4);
  for (int i = 0; i < 5000; ++i) {
    const Pose4Dof next = pose * Pose4Dof(Vector3(0.01, 0.002, -0.001), 0.003);
    drift.Step(i * kDt, kDt, pose, next);
    pose = next;
  }
  EXPECT_EQ(drift.draws(), 0u);
  EXPECT_EQ(drift.T_O_W().position(), Vector3::Zero());
  EXPECT_EQ(drift.T_O_W().yaw(), 0.0);
  const Pose4Dof estimate = drift.Estimate(pose);
  EXPECT_EQ(estimate.position(), pose.position());
  EXPECT_EQ(estimate.yaw(), pose.yaw());
}

TEST(OdometryDriftTest, ConstantBiasGrowsLinearlyAlongAStraightFlight) {
  // One draw (at t = 0) for the whole flight; no yaw bias.
  OdometryDrift drift(Level(0.01, 0.005, 0.0, 1e6), 3);
  const double heading = 0.7;
  Pose4Dof pose(Vector3(5.0, 5.0, 0.0), heading);
  double error_at_50 = 0.0;
  for (int i = 0; i < 10000; ++i) {
    const Pose4Dof next = pose * Pose4Dof(Vector3(0.01, 0.0, 0.0), 0.0);  // 1 m/s forward
    drift.Step(i * kDt, kDt, pose, next);
    pose = next;
    const double t = (i + 1) * kDt;
    if (i + 1 == 5000) error_at_50 = (drift.Estimate(pose).position() - pose.position()).norm();
    if ((i + 1) % 2500 == 0) {
      // The estimate moves by the body-frame bias along the (here constant) heading.
      const Vector3 expected = YawRotation(heading) * drift.bias_B() * t;
      const Vector3 error = drift.Estimate(pose).position() - pose.position();
      EXPECT_NEAR((error - expected).norm(), 0.0, 1e-9 * t) << "t = " << t;
      EXPECT_NEAR(drift.Estimate(pose).yaw(), pose.yaw(), 1e-12);
    }
  }
  EXPECT_EQ(drift.draws(), 1u);
  ASSERT_GT(drift.bias_B().norm(), 0.0);
  const double error_at_100 = (drift.Estimate(pose).position() - pose.position()).norm();
  EXPECT_NEAR(error_at_100, 2.0 * error_at_50, 1e-9);
  EXPECT_NEAR(error_at_100, drift.bias_B().norm() * 100.0, 1e-9);
}

TEST(OdometryDriftTest, YawBiasTurnsTheEstimateAboutTheRobotNotTheOrigin) {
  OdometryDrift drift(Level(0.0, 0.0, 0.01), 5);
  const Pose4Dof hover(Vector3(50.0, 0.0, 0.0), 0.0);  // 50 m from the origin
  double expected_yaw_error = 0.0;
  for (int i = 0; i < 6000; ++i) {
    drift.Step(i * kDt, kDt, hover, hover);
    expected_yaw_error += drift.yaw_bias() * kDt;
  }
  EXPECT_EQ(drift.draws(), 6u);
  const Pose4Dof estimate = drift.Estimate(hover);
  const double yaw_error = WrapAngle(estimate.yaw() - hover.yaw());
  EXPECT_NEAR(yaw_error, expected_yaw_error, 1e-12);
  ASSERT_GT(std::abs(yaw_error), 1e-3);
  // The robot did not move, so neither did its estimate. The original world-frame model
  // would have swung it about the origin by 50 m * |yaw error|.
  const double position_error = (estimate.position() - hover.position()).norm();
  EXPECT_LT(position_error, 1e-9);
  EXPECT_GT(50.0 * std::abs(yaw_error), 0.05);
}

TEST(OdometryDriftTest, DrawsAreTruncatedNormals) {
  // Unit sigmas, a redraw every tick: the biases are the draws themselves.
  OdometryDrift drift(Level(1.0, 1.0, 1.0, 1.0), 17);
  const Pose4Dof pose(Vector3::Zero(), 0.0);
  double sum = 0.0;
  double sum2 = 0.0;
  double max_abs = 0.0;
  int beyond_2_5 = 0;
  int n = 0;
  for (int i = 0; i < 20000; ++i) {
    drift.Step(i * 1.0, 1.0, pose, pose);
    for (const double x :
         {drift.bias_B().x(), drift.bias_B().y(), drift.bias_B().z(), drift.yaw_bias()}) {
      sum += x;
      sum2 += x * x;
      max_abs = std::max(max_abs, std::abs(x));
      beyond_2_5 += std::abs(x) > 2.5;
      ++n;
    }
  }
  EXPECT_EQ(drift.draws(), 20000u);
  EXPECT_LE(max_abs, 3.0);
  // P(|x| > 2.5 | |x| <= 3) = 0.00975: the tail is there, only cut at 3.
  EXPECT_NEAR(static_cast<double>(beyond_2_5) / n, 0.00975, 0.003);
  const double mean = sum / n;
  const double std = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.015);
  // Std of N(0, 1) truncated at +-3: sqrt(1 - 6 phi(3) / (2 Phi(3) - 1)) = 0.98658.
  EXPECT_NEAR(std, 0.98658, 0.01);
}

TEST(OdometryDriftTest, SameSeedSameSequence) {
  const DriftConfig config = Level(0.03, 0.01, 0.007);
  const auto fly = [&](uint64_t seed) {
    OdometryDrift drift(config, seed);
    Pose4Dof pose(Vector3::Zero(), 0.0);
    for (int i = 0; i < 3000; ++i) {
      const Pose4Dof next = pose * Pose4Dof(Vector3(0.01, 0.0, 0.0), 0.001);
      drift.Step(i * kDt, kDt, pose, next);
      pose = next;
    }
    return drift.T_O_W();
  };
  const Pose4Dof a = fly(42);
  const Pose4Dof b = fly(42);
  EXPECT_EQ(a.position(), b.position());
  EXPECT_EQ(a.yaw(), b.yaw());
  EXPECT_FALSE(a.IsApprox(fly(43), 1e-6));
}

TEST(OdometryDriftTest, RedrawsFollowSimTimeWhateverTheTick) {
  const DriftConfig config = Level(0.01, 0.01, 0.01);
  OdometryDrift fine(config, 8);
  OdometryDrift coarse(config, 8);
  const Pose4Dof pose(Vector3::Zero(), 0.0);
  for (int i = 0; i < 2500; ++i) fine.Step(i * 0.01, 0.01, pose, pose);
  for (int i = 0; i < 100; ++i) coarse.Step(i * 0.25, 0.25, pose, pose);
  EXPECT_EQ(fine.draws(), 3u);  // t = 0, 10, 20
  EXPECT_EQ(coarse.draws(), 3u);
  EXPECT_EQ(fine.bias_B(), coarse.bias_B());
  EXPECT_EQ(fine.yaw_bias(), coarse.yaw_bias());
}

// --- The paper's drift table: error after 100 m of a maze-like corridor walk -------------

struct Errors {
  double position_m;
  double yaw_deg;
};

// 1 m/s straight segments of 3-4 m with instant +-90 degree turns.
Errors ConstantSpeedWalk(const DriftConfig& config, uint64_t seed) {
  OdometryDrift drift(config, seed);
  Rng walk(seed, "test/corridor_walk");
  Pose4Dof pose(Vector3::Zero(), 0.0);
  double segment_left = walk.Uniform(3.0, 4.0);
  for (int i = 0; i < 10000; ++i) {  // 100 m
    double turn = 0.0;
    segment_left -= 0.01;
    if (segment_left <= 0.0) {
      turn = walk.Bernoulli(0.5) ? std::numbers::pi / 2 : -std::numbers::pi / 2;
      segment_left = walk.Uniform(3.0, 4.0);
    }
    const Pose4Dof next = pose * Pose4Dof(Vector3(0.01, 0.0, 0.0), turn);
    drift.Step(i * kDt, kDt, pose, next);
    pose = next;
  }
  const Pose4Dof estimate = drift.Estimate(pose);
  return {(estimate.position() - pose.position()).norm(),
          std::abs(WrapAngle(estimate.yaw() - pose.yaw())) * kRadToDeg};
}

// The same corridors flown by the vehicle: it stops at each corner and turns while it sets off.
Errors VehicleWalk(const DriftConfig& config, uint64_t seed) {
  OdometryDrift drift(config, seed);
  Rng walk(seed, "test/corridor_walk");
  Vehicle vehicle(VehicleConfig{}, Pose4Dof(Vector3::Zero(), 0.0));
  Vector3 corner = Vector3::Zero();
  double heading = 0.0;
  double travelled = 0.0;
  int tick = 0;
  while (travelled < 100.0) {
    corner += YawRotation(heading) * Vector3(walk.Uniform(3.0, 4.0), 0.0, 0.0);
    vehicle.SetTarget(Pose4Dof(corner, heading), 0.0);
    while (!vehicle.AtTarget() && travelled < 100.0) {
      const Pose4Dof before = vehicle.pose_W();
      vehicle.Step(kDt);
      drift.Step(tick++ * kDt, kDt, before, vehicle.pose_W());
      travelled += (vehicle.pose_W().position() - before.position()).norm();
    }
    heading += walk.Bernoulli(0.5) ? std::numbers::pi / 2 : -std::numbers::pi / 2;
  }
  const Pose4Dof estimate = drift.Estimate(vehicle.pose_W());
  return {(estimate.position() - vehicle.pose_W().position()).norm(),
          std::abs(WrapAngle(estimate.yaw() - vehicle.pose_W().yaw())) * kRadToDeg};
}

struct MeanStd {
  double mean;
  double std;
};
MeanStd Stats(const std::vector<double>& x) {
  double sum = 0.0;
  for (double v : x) sum += v;
  const double mean = sum / x.size();
  double ss = 0.0;
  for (double v : x) ss += (v - mean) * (v - mean);
  return {mean, std::sqrt(ss / (x.size() - 1))};  // sample std, as over runs
}

TEST(OdometryDriftTest, PaperDriftTableAfter100m) {
  struct Row {
    const char* name;
    double factor;
    double paper_position_m;
    double paper_yaw_deg;
  };
  const Row rows[] = {{"light", 1, 0.31, 0.95},
                      {"moderate", 2, 0.56, 2.10},
                      {"strong", 4, 1.14, 4.59},
                      {"severe", 8, 2.76, 8.85}};
  // The first 10 as in the paper; all of them for a steadier mean (100 seeds take ~6 s).
  constexpr uint64_t kSeeds = 30;
  double last_position = 0.0;
  double last_yaw = 0.0;
  std::printf("error after 100 m, mean +- std: seeds 1-10 | seeds 1-%d | paper\n",
              static_cast<int>(kSeeds));
  for (const Row& row : rows) {
    DriftConfig config = Level(0.00375 * row.factor, 0.00125 * row.factor, 0.000875 * row.factor);
    config.level = row.name;
    for (const bool vehicle : {false, true}) {
      std::vector<double> position;
      std::vector<double> yaw;
      for (uint64_t seed = 1; seed <= kSeeds; ++seed) {
        const Errors e = vehicle ? VehicleWalk(config, seed) : ConstantSpeedWalk(config, seed);
        position.push_back(e.position_m);
        yaw.push_back(e.yaw_deg);
      }
      const MeanStd p10 = Stats({position.begin(), position.begin() + 10});
      const MeanStd y10 = Stats({yaw.begin(), yaw.begin() + 10});
      const MeanStd p = Stats(position);
      const MeanStd y = Stats(yaw);
      std::printf(
          "%-8s %-8s %.2f +- %.2f m %5.2f +- %4.2f deg | %.2f +- %.2f m %5.2f +- %4.2f deg"
          " | %.2f m %.2f deg\n",
          row.name, vehicle ? "vehicle" : "constant", p10.mean, p10.std, y10.mean, y10.std, p.mean,
          p.std, y.mean, y.std, row.paper_position_m, row.paper_yaw_deg);
      RecordProperty(std::string(row.name) + (vehicle ? "_vehicle" : "_constant"),
                     std::to_string(p10.mean) + " m, " + std::to_string(y10.mean) + " deg");
      // Same order of magnitude as the paper, and growing with the level.
      EXPECT_GT(p.mean, 0.5 * row.paper_position_m) << row.name;
      EXPECT_LT(p.mean, 2.0 * row.paper_position_m) << row.name;
      EXPECT_GT(y.mean, 0.5 * row.paper_yaw_deg) << row.name;
      EXPECT_LT(y.mean, 2.0 * row.paper_yaw_deg) << row.name;
      if (vehicle) continue;
      EXPECT_GT(p.mean, last_position);
      EXPECT_GT(y.mean, last_yaw);
      last_position = p.mean;
      last_yaw = y.mean;
    }
  }
}

TEST(OdometryDriftTest, ConfigValidationIsEnforced) {
  DriftConfig bad = Level(-1.0, 0.0, 0.0);
  bad.redraw_period_s = 0.0;
  EXPECT_EQ(ValidateConfig(bad).errors().size(), 2u);
}

TEST(OdometryDriftDeathTest, InvalidConfigAborts) {
  DriftConfig bad = Level(-1.0, 0.0, 0.0);
  EXPECT_DEATH(OdometryDrift(bad, 1), "invalid DriftConfig");
}

}  // namespace
}  // namespace glocal::sensing
