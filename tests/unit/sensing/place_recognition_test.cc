#include "glocal/sensing/place_recognition.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

namespace glocal::sensing {
namespace {

// A scripted true trajectory: the pose at each time, in integer milliseconds.
using Trajectory = std::function<Pose4Dof(int64_t ms)>;

const Pose4Dof kOutside(Vector3(30.0, 0.0, 0.0), 0.0);

PlaceRecognitionConfig OneArea(double probability_per_s) {
  PlaceRecognitionConfig config;
  RecognizableArea area;
  area.center = {0.0, 0.0, 0.0};
  area.radius_m = 5.0;
  area.detection_probability_per_s = probability_per_s;
  config.areas = {area};
  return config;
}

PlaceRecognitionConfig Exact(PlaceRecognitionConfig config) {
  config.sigma_xy_m = 0.0;
  config.sigma_z_m = 0.0;
  config.sigma_yaw_rad = 0.0;
  return config;
}

struct Delivered {
  LoopClosureEvent event;
  SimTime at;
};

// Ticks from 0 to duration, calling Update and TakeDue every tick.
std::vector<Delivered> RunTrajectory(PlaceRecognition& pr, const Trajectory& trajectory,
                                     int64_t duration_ms, int64_t tick_ms) {
  std::vector<Delivered> delivered;
  for (int64_t ms = 0; ms <= duration_ms; ms += tick_ms) {
    const SimTime now = SimTime::FromNanoseconds(ms * 1'000'000);
    pr.Update(now, trajectory(ms));
    for (const LoopClosureEvent& e : pr.TakeDue(now)) delivered.push_back({e, now});
  }
  return delivered;
}

SimTime Seconds(double s) { return SimTime::FromSeconds(s); }

TEST(PlaceRecognitionTest, NoAreasNoClosures) {
  PlaceRecognition pr(PlaceRecognitionConfig{}, 1);
  const auto delivered = RunTrajectory(
      pr, [](int64_t ms) { return Pose4Dof(Vector3(0.001 * ms, 0, 0), 0); }, 200'000, 100);
  EXPECT_TRUE(delivered.empty());
  EXPECT_EQ(pr.pending(), 0u);
}

TEST(PlaceRecognitionTest, ClosesOnTheSecondVisitOnlyAndDeliversAfterTheDelay) {
  PlaceRecognition pr(Exact(OneArea(1.0)), 1);
  const Pose4Dof first(Vector3(1.0, 0.0, 0.0), 0.2);
  const Pose4Dof second(Vector3(-2.0, 1.0, 0.5), 1.0);
  const auto trajectory = [&](int64_t ms) {
    if (ms < 5'000) return first;  // visit 1: [0, 5) s
    if (ms < 20'000) return kOutside;
    return second;  // visit 2: from 20 s
  };
  std::vector<LoopClosureEvent> due;
  for (int64_t ms = 0; ms <= 60'000; ms += 100) {
    const SimTime now = SimTime::FromNanoseconds(ms * 1'000'000);
    pr.Update(now, trajectory(ms));
    const auto taken = pr.TakeDue(now);
    if (ms < 32'000) {
      ASSERT_TRUE(taken.empty()) << ms;  // detected at 20 s, delivered at 20 + 12 s
      // Detected exactly when the second visit began, none during the first.
      EXPECT_EQ(pr.pending(), ms < 20'000 ? 0u : 1u) << ms;
    }
    if (ms == 32'000) {
      ASSERT_EQ(taken.size(), 1u);
    }
    due.insert(due.end(), taken.begin(), taken.end());
  }
  ASSERT_EQ(due.size(), 1u);  // one per pair of visits, however long the stay
  const LoopClosureEvent& e = due[0];
  EXPECT_EQ(e.stamp_from, Seconds(0.0));  // the earlier visit's entry
  EXPECT_EQ(e.stamp_to, Seconds(20.0));
  EXPECT_EQ(e.detected, Seconds(20.0));
  EXPECT_EQ(e.area, 0u);
  EXPECT_TRUE(e.T_from_to.IsApprox(first.Inverse() * second, 1e-12));
  EXPECT_EQ(pr.pending(), 0u);
}

TEST(PlaceRecognitionTest, WaitsForTheMinimumRevisitInterval) {
  PlaceRecognition pr(Exact(OneArea(1.0)), 1);
  const auto delivered = RunTrajectory(
      pr,
      [](int64_t ms) {
        if (ms >= 5'000 && ms < 8'000) return kOutside;  // back after 3 s
        return Pose4Dof(Vector3(0.0001 * ms, 0.0, 0.0), 0.0);
      },
      60'000, 100);
  ASSERT_EQ(delivered.size(), 1u);
  // The first visit ended at 5 s: recognisable from 5 + 10 s.
  EXPECT_EQ(delivered[0].event.stamp_from, Seconds(0.0));
  EXPECT_EQ(delivered[0].event.stamp_to, Seconds(15.0));
  EXPECT_EQ(delivered[0].at, Seconds(27.0));
}

TEST(PlaceRecognitionTest, EveryPairOfVisitsClosesOnceInDetectionOrder) {
  PlaceRecognition pr(Exact(OneArea(1.0)), 1);
  const auto delivered = RunTrajectory(
      pr,
      [](int64_t ms) {
        const bool inside = ms < 2'000 || (ms >= 14'000 && ms < 16'000) || ms >= 30'000;
        return inside ? Pose4Dof(Vector3(0.5, -0.5, 0.0), 0.1 * (ms / 1000)) : kOutside;
      },
      80'000, 100);
  ASSERT_EQ(delivered.size(), 3u);
  EXPECT_EQ(delivered[0].event.stamp_from, Seconds(0.0));
  EXPECT_EQ(delivered[0].event.stamp_to, Seconds(14.0));
  EXPECT_EQ(delivered[1].event.stamp_from, Seconds(0.0));
  EXPECT_EQ(delivered[1].event.stamp_to, Seconds(30.0));
  EXPECT_EQ(delivered[2].event.stamp_from, Seconds(14.0));
  EXPECT_EQ(delivered[2].event.stamp_to, Seconds(30.0));
}

TEST(PlaceRecognitionTest, NoiseStatistics) {
  PlaceRecognitionConfig config = OneArea(1.0);
  config.min_revisit_interval_s = 0.0;
  PlaceRecognition pr(config, 7);
  // 80 one-second visits, two seconds apart, each entered at a different pose.
  const auto pose_at = [](int64_t ms) {
    const double k = static_cast<double>(ms / 2'000);
    return Pose4Dof(Vector3(std::cos(k), std::sin(0.7 * k), 0.3 * std::cos(1.3 * k)), 0.1 * k);
  };
  const auto delivered = RunTrajectory(
      pr, [&](int64_t ms) { return ms % 2'000 < 1'000 ? pose_at(ms) : kOutside; }, 171'000, 100);
  ASSERT_EQ(delivered.size(), 80u * 79u / 2u);
  double sum[4] = {0, 0, 0, 0};
  double sum2[4] = {0, 0, 0, 0};
  for (const Delivered& d : delivered) {
    const int64_t from_ms = d.event.stamp_from.nanoseconds() / 1'000'000;
    const int64_t to_ms = d.event.stamp_to.nanoseconds() / 1'000'000;
    const Pose4Dof truth = pose_at(from_ms).Inverse() * pose_at(to_ms);
    const Vector3 dp = d.event.T_from_to.position() - truth.position();
    const double e[4] = {dp.x(), dp.y(), dp.z(), WrapAngle(d.event.T_from_to.yaw() - truth.yaw())};
    for (int k = 0; k < 4; ++k) {
      sum[k] += e[k];
      sum2[k] += e[k] * e[k];
    }
  }
  const double n = static_cast<double>(delivered.size());
  const double sigma[4] = {0.15, 0.15, 0.05, 0.05};
  for (int k = 0; k < 4; ++k) {
    const double mean = sum[k] / n;
    const double std = std::sqrt(sum2[k] / n - mean * mean);
    EXPECT_NEAR(mean, 0.0, 4.0 * sigma[k] / std::sqrt(n)) << k;
    EXPECT_NEAR(std, sigma[k], 0.06 * sigma[k]) << k;
  }
}

// Revisit eligible from 11 s on (the first visit ends at 1 s), then inside for good.
Pose4Dof RevisitAt11s(int64_t ms) {
  return (ms < 1'000 || ms >= 11'000) ? Pose4Dof(Vector3(1.0, 2.0, 0.0), 0.5) : kOutside;
}

TEST(PlaceRecognitionTest, RatePerSecondDoesNotDependOnTheUpdatePeriod) {
  // P(detected within 5 s of becoming eligible) = 1 - 0.9^5 = 0.4095 for p = 0.1 per second.
  for (const double period : {1.0, 0.5}) {
    PlaceRecognitionConfig config = OneArea(0.1);
    config.update_period_s = period;
    int detected = 0;
    constexpr int kSeeds = 2000;
    for (int seed = 0; seed < kSeeds; ++seed) {
      PlaceRecognition pr(config, seed);
      for (int64_t ms = 0; ms < 16'000; ms += 100) {
        pr.Update(SimTime::FromNanoseconds(ms * 1'000'000), RevisitAt11s(ms));
      }
      detected += pr.pending() > 0;
    }
    EXPECT_NEAR(static_cast<double>(detected) / kSeeds, 1.0 - std::pow(0.9, 5.0), 0.035)
        << "update period " << period;
  }
}

TEST(PlaceRecognitionTest, DeterministicPerSeedAndIndependentOfTheTick) {
  const auto run = [](uint64_t seed, int64_t tick_ms) {
    PlaceRecognition pr(OneArea(0.1), seed);
    return RunTrajectory(pr, RevisitAt11s, 120'000, tick_ms);
  };
  const auto same = [](const std::vector<Delivered>& a, const std::vector<Delivered>& b) {
    if (a.size() != b.size()) return false;
    for (size_t i = 0; i < a.size(); ++i) {
      const LoopClosureEvent& x = a[i].event;
      const LoopClosureEvent& y = b[i].event;
      if (x.stamp_from != y.stamp_from || x.stamp_to != y.stamp_to || x.detected != y.detected ||
          x.T_from_to.position() != y.T_from_to.position() ||
          x.T_from_to.yaw() != y.T_from_to.yaw()) {
        return false;
      }
    }
    return true;
  };
  const auto reference = run(3, 100);
  ASSERT_EQ(reference.size(), 1u);  // almost surely detected within 109 s
  EXPECT_TRUE(same(reference, run(3, 100)));
  EXPECT_TRUE(same(reference, run(3, 50)));
  EXPECT_TRUE(same(reference, run(3, 250)));
  int differing = 0;
  for (uint64_t seed = 4; seed < 8; ++seed) differing += !same(reference, run(seed, 100));
  EXPECT_GE(differing, 3);
}

TEST(PlaceRecognitionTest, ConfigValidation) {
  EXPECT_TRUE(ValidateConfig(OneArea(0.1)).ok());
  PlaceRecognitionConfig bad = OneArea(1.5);
  bad.areas[0].center = {1.0, 2.0};
  bad.areas[0].radius_m = 0.0;
  bad.update_period_s = 0.0;
  bad.min_revisit_interval_s = -1.0;
  bad.sigma_xy_m = -0.1;
  bad.delay_s = -1.0;
  bad.information_diag = {1.0, 2.0, 0.0, 4.0};
  const ConfigErrors errors = ValidateConfig(bad, "place_recognition");
  EXPECT_EQ(errors.errors().size(), 8u) << errors.ToString();
  EXPECT_NE(errors.ToString().find("place_recognition.areas[0].detection_probability_per_s: 1.5"),
            std::string::npos)
      << errors.ToString();
  EXPECT_NE(errors.ToString().find("information_diag[2]: 0: must be > 0"), std::string::npos);
}

}  // namespace
}  // namespace glocal::sensing
