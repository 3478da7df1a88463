#include "glocal/evaluation/trajectory.h"

#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

namespace glocal::evaluation {
namespace {

SimTime Seconds(double s) { return SimTime::FromSeconds(s); }

TEST(TrajectoryMetrics, EmptyHasNoErrorAndNoDistance) {
  const TrajectoryMetrics metrics;
  EXPECT_TRUE(metrics.empty());
  EXPECT_EQ(metrics.distance_m(), 0.0);
  EXPECT_EQ(metrics.position_error_m(), 0.0);
  EXPECT_FALSE(metrics.position_error_at_m(0.0).has_value());
  EXPECT_EQ(metrics.hash(), 0xcbf29ce484222325ULL);  // FNV-1a offset basis
}

TEST(TrajectoryMetrics, DistanceOfAPolyline) {
  TrajectoryMetrics metrics;
  const std::vector<Vector3> points = {{0, 0, 0}, {3, 0, 0}, {3, 4, 0}, {3, 4, 12}, {3, 4, 12}};
  for (size_t i = 0; i < points.size(); ++i) {
    metrics.Add(Seconds(i), Pose4Dof(points[i], 0.0), Pose4Dof(points[i], 0.0));
  }
  EXPECT_DOUBLE_EQ(metrics.distance_m(), 19.0);
  EXPECT_DOUBLE_EQ(metrics.samples()[2].distance_m, 7.0);
  EXPECT_EQ(metrics.position_error_m(), 0.0);
  EXPECT_EQ(metrics.size(), 5u);
}

TEST(TrajectoryMetrics, ErrorsNowAndMaxima) {
  TrajectoryMetrics metrics;
  metrics.Add(Seconds(0), Pose4Dof({0, 0, 0}, 0.0), Pose4Dof({0, 0, 0}, 0.0));
  metrics.Add(Seconds(1), Pose4Dof({1, 0, 0}, 3.1), Pose4Dof({1, 3, 4}, -3.1));
  metrics.Add(Seconds(2), Pose4Dof({2, 0, 0}, 0.5), Pose4Dof({2, 0, 1}, 0.45));
  EXPECT_DOUBLE_EQ(metrics.position_error_m(), 1.0);
  EXPECT_NEAR(metrics.yaw_error_rad(), 0.05, 1e-12);
  EXPECT_DOUBLE_EQ(metrics.max_position_error_m(), 5.0);
  // 3.1 vs -3.1 differ by 2 pi - 6.2 across the wrap, not by 6.2.
  EXPECT_NEAR(metrics.max_yaw_error_rad(), 2 * M_PI - 6.2, 1e-12);
}

TEST(TrajectoryMetrics, ErrorAtDistanceInterpolatesBetweenSamples) {
  // A straight flight sampled every 30 m whose error grows by 1 cm per metre along y.
  TrajectoryMetrics metrics;
  for (int i = 0; i <= 4; ++i) {
    const double d = 30.0 * i;
    metrics.Add(Seconds(3 * i), Pose4Dof({d, 0, 0}, 0.0), Pose4Dof({d, 0.01 * d, 0}, 0.001 * d));
  }
  ASSERT_DOUBLE_EQ(metrics.distance_m(), 120.0);
  EXPECT_NEAR(*metrics.position_error_at_m(100.0), 1.0, 1e-12);
  EXPECT_NEAR(*metrics.yaw_error_at_m(100.0), 0.1, 1e-12);
  EXPECT_NEAR(*metrics.position_error_at_m(30.0), 0.3, 1e-12);  // exactly at a sample
  EXPECT_NEAR(*metrics.position_error_at_m(120.0), 1.2, 1e-12);
  EXPECT_EQ(*metrics.position_error_at_m(0.0), 0.0);
  EXPECT_EQ(*metrics.position_error_at_m(-5.0), 0.0);
  EXPECT_FALSE(metrics.position_error_at_m(120.5).has_value());
  EXPECT_FALSE(metrics.yaw_error_at_m(121.0).has_value());
  EXPECT_FALSE(metrics.position_error_at_m(std::nan("")).has_value());
}

TEST(TrajectoryMetrics, ErrorAtDistanceIsTheFirstTimeItWasReached) {
  // Out 10 m, hover (error keeps growing), back 10 m: distance 10 is first reached at t = 1.
  TrajectoryMetrics metrics;
  metrics.Add(Seconds(0), Pose4Dof({0, 0, 0}, 0), Pose4Dof({0, 0, 0}, 0));
  metrics.Add(Seconds(1), Pose4Dof({10, 0, 0}, 0), Pose4Dof({10, 1, 0}, 0));
  metrics.Add(Seconds(2), Pose4Dof({10, 0, 0}, 0), Pose4Dof({10, 5, 0}, 0));
  metrics.Add(Seconds(3), Pose4Dof({0, 0, 0}, 0), Pose4Dof({0, 7, 0}, 0));
  EXPECT_NEAR(*metrics.position_error_at_m(10.0), 1.0, 1e-12);
  EXPECT_NEAR(*metrics.position_error_at_m(15.0), 6.0, 1e-12);  // halfway back: 5 -> 7
}

TEST(TrajectoryMetrics, YawErrorInterpolatesTheShortWayAcrossPi) {
  TrajectoryMetrics metrics;
  metrics.Add(Seconds(0), Pose4Dof({0, 0, 0}, 0.0), Pose4Dof({0, 0, 0}, 3.0));
  metrics.Add(Seconds(1), Pose4Dof({2, 0, 0}, 0.0), Pose4Dof({2, 0, 0}, -3.0));
  // Signed errors +3.0 and -3.0 = +3.283 unwrapped: halfway is pi, not 0.
  EXPECT_NEAR(*metrics.yaw_error_at_m(1.0), M_PI, 1e-9);
}

// FNV-1a written out over the bytes of every true sample, as the header documents.
uint64_t ReferenceHash(const std::vector<std::array<double, 5>>& samples) {
  uint64_t hash = 0xcbf29ce484222325ULL;
  for (const auto& s : samples) {
    uint64_t words[5];
    words[0] = static_cast<uint64_t>(SimTime::FromSeconds(s[0]).nanoseconds());
    for (int k = 1; k < 4; ++k) words[k] = std::bit_cast<uint64_t>(s[k]);
    words[4] = std::bit_cast<uint64_t>(WrapAngle(s[4]));  // Pose4Dof keeps yaw wrapped
    for (uint64_t w : words) {
      unsigned char bytes[8];
      for (int b = 0; b < 8; ++b) bytes[b] = static_cast<unsigned char>(w >> (8 * b));
      for (unsigned char byte : bytes) {
        hash ^= byte;
        hash *= 0x100000001b3ULL;
      }
    }
  }
  return hash;
}

TrajectoryMetrics FromSamples(const std::vector<std::array<double, 5>>& samples,
                              double estimate_offset = 0.0) {
  TrajectoryMetrics metrics;
  for (const auto& s : samples) {
    const Pose4Dof true_W({s[1], s[2], s[3]}, s[4]);
    const Pose4Dof estimate_O({s[1] + estimate_offset, s[2], s[3]}, s[4]);
    metrics.Add(SimTime::FromSeconds(s[0]), true_W, estimate_O);
  }
  return metrics;
}

TEST(TrajectoryMetrics, HashIsTheDocumentedFnv1aOfTheTrueSamples) {
  const std::vector<std::array<double, 5>> samples = {
      {0.0, 0.0, 0.0, 1.0, 0.0}, {0.1, 0.1, 0.02, 1.0, 0.25}, {0.2, 0.2, 0.05, 1.01, 0.5}};
  const TrajectoryMetrics a = FromSamples(samples);
  EXPECT_EQ(a.hash(), ReferenceHash(samples));
  // Stable: the same samples again, and the estimate does not enter it.
  EXPECT_EQ(FromSamples(samples).hash(), a.hash());
  EXPECT_EQ(FromSamples(samples, 0.5).hash(), a.hash());
  // One ulp in one coordinate, or one nanosecond, changes it.
  auto ulp = samples;
  ulp[1][2] = std::nextafter(ulp[1][2], 1.0);
  EXPECT_NE(FromSamples(ulp).hash(), a.hash());
  // Yaw is stored wrapped (which rounds), so change it by the smallest step that survives.
  auto yaw_step = samples;
  yaw_step[2][4] += 1e-15;
  ASSERT_NE(Pose4Dof(Vector3::Zero(), yaw_step[2][4]).yaw(), Pose4Dof(Vector3::Zero(), 0.5).yaw());
  EXPECT_NE(FromSamples(yaw_step).hash(), a.hash());
  TrajectoryMetrics later;
  for (size_t i = 0; i < samples.size(); ++i) {
    const auto& s = samples[i];
    const int64_t ns = SimTime::FromSeconds(s[0]).nanoseconds() + (i == 2 ? 1 : 0);
    later.Add(SimTime::FromNanoseconds(ns), Pose4Dof({s[1], s[2], s[3]}, s[4]),
              Pose4Dof({s[1], s[2], s[3]}, s[4]));
  }
  EXPECT_NE(later.hash(), a.hash());
}

TEST(TrajectoryMetrics, ASampleOlderThanTheLastIsRejectedAndChangesNothing) {
  TrajectoryMetrics metrics;
  EXPECT_TRUE(metrics.Add(Seconds(1), Pose4Dof(), Pose4Dof()));
  EXPECT_TRUE(metrics.Add(Seconds(1), Pose4Dof({1, 0, 0}, 0), Pose4Dof()));  // equal times: ok
  const uint64_t hash = metrics.hash();
  EXPECT_FALSE(metrics.Add(Seconds(0.5), Pose4Dof({9, 0, 0}, 0), Pose4Dof({0, 9, 0}, 0)));
  EXPECT_EQ(metrics.size(), 2u);
  EXPECT_EQ(metrics.hash(), hash);
  EXPECT_DOUBLE_EQ(metrics.distance_m(), 1.0);
  EXPECT_DOUBLE_EQ(metrics.max_position_error_m(), 1.0);
}

}  // namespace
}  // namespace glocal::evaluation
