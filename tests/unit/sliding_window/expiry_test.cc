// Expiry policies of the sliding window: which scans stay, by time (also when only the clock
// advances), count, path length, predicted drift uncertainty, and the max_scans cap. Scans are
// cast in the room world at chosen stamps and poses.

#include <cmath>
#include <cstddef>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "glocal/sliding_window/sliding_window.h"
#include "test_support.h"

namespace glocal::sliding_window {
namespace {

using test::RoomScanner;

SimTime Stamp(size_t k) { return SimTime::FromNanoseconds(static_cast<int64_t>(k) * 100'000'000); }

// Body positions sweeping x back and forth over [x_lo, x_hi] at `step_m` per scan: the path
// grows without bound while the displacement between any two scans stays below x_hi - x_lo.
Vector3 Sweep(size_t k, double step_m, double x_lo, double x_hi) {
  const int32_t steps = static_cast<int32_t>(std::lround((x_hi - x_lo) / step_m));
  const int32_t phase = static_cast<int32_t>(k % (2 * static_cast<size_t>(steps)));
  const int32_t i = phase <= steps ? phase : 2 * steps - phase;
  return Vector3(x_lo + i * step_m, 0.5, 0.0);
}

// Feeds scans k = 0 .. n - 1 at Stamp(k) from the body positions `position(k)`, yaw turning
// slowly, and checks after each one that the window holds scans [first(k), k].
template <class Position, class First>
void FeedAndCheck(SlidingWindow& window, RoomScanner& scanner, size_t n, Position position,
                  First first) {
  for (size_t k = 0; k < n; ++k) {
    const Transform T_O_S = scanner.SensorPose(position(k), 0.05 * static_cast<double>(k));
    ASSERT_TRUE(window.AddScan(Stamp(k), T_O_S, scanner.Scan(T_O_S)).ok()) << k;
    const size_t oldest = first(k);
    ASSERT_EQ(window.num_scans(), k - oldest + 1) << "after scan " << k;
    ASSERT_EQ(window.oldest_stamp(), Stamp(oldest)) << "after scan " << k;
    ASSERT_EQ(window.newest_stamp(), Stamp(k));
  }
  EXPECT_EQ(window.stats().scans_integrated, n);
  EXPECT_EQ(window.stats().scans_expired, n - window.num_scans());
}

Vector3 Still(size_t) { return Vector3(-1.0, 0.5, 0.0); }

TEST(SlidingWindowExpiry, TimeKeepsScansUpToTimeSOld) {
  SlidingWindowConfig config = test::WindowConfig("time");
  config.expiry.time_s = 2.0;
  SlidingWindow window(config);
  RoomScanner scanner;
  // 10 Hz: a scan exactly 2 s old stays (older than, not as old as), so 21 scans.
  FeedAndCheck(window, scanner, 51, Still, [](size_t k) { return k < 20 ? 0 : k - 20; });
  EXPECT_EQ(window.stats().peak_scans, 21u);
  EXPECT_FALSE(window.tsdf().empty());
}

TEST(SlidingWindowExpiry, TimeExpiresByTheClockWithoutNewScans) {
  SlidingWindowConfig config = test::WindowConfig("time");
  config.expiry.time_s = 2.0;
  SlidingWindow window(config);
  RoomScanner scanner;
  FeedAndCheck(window, scanner, 31, Still, [](size_t k) { return k < 20 ? 0 : k - 20; });
  ASSERT_EQ(window.oldest_stamp(), Stamp(10));

  // A clock behind the newest scan changes nothing.
  window.Advance(Stamp(25));
  EXPECT_EQ(window.num_scans(), 21u);
  // At 4.0 s the scans of 2.0 s and later stay.
  window.Advance(Stamp(40));
  EXPECT_EQ(window.num_scans(), 11u);
  EXPECT_EQ(window.oldest_stamp(), Stamp(20));
  EXPECT_EQ(window.newest_stamp(), Stamp(30));
  // Just past 3.0 s + 2 s everything has left, and every block was freed with its scans.
  window.Advance(Stamp(50) + SimTime::FromNanoseconds(1));
  EXPECT_EQ(window.num_scans(), 0u);
  EXPECT_EQ(window.oldest_stamp(), std::nullopt);
  EXPECT_EQ(window.newest_stamp(), std::nullopt);
  EXPECT_EQ(window.stats().scans_expired, 31u);
  EXPECT_TRUE(window.tsdf().empty()) << window.tsdf().num_blocks() << " blocks left";
}

TEST(SlidingWindowExpiry, CountKeepsTheLastCountScans) {
  SlidingWindowConfig config = test::WindowConfig("count");
  config.expiry.count = 5;
  SlidingWindow window(config);
  RoomScanner scanner;
  FeedAndCheck(window, scanner, 12, Still, [](size_t k) { return k < 4 ? 0 : k - 4; });
  // The clock does not expire by count.
  window.Advance(Stamp(100000));
  EXPECT_EQ(window.num_scans(), 5u);
  EXPECT_EQ(window.oldest_stamp(), Stamp(7));
}

TEST(SlidingWindowExpiry, DistanceIsThePathLengthNotTheDisplacement) {
  SlidingWindowConfig config = test::WindowConfig("distance");
  config.expiry.distance_m = 1.1;
  SlidingWindow window(config);
  RoomScanner scanner;
  // 0.25 m per scan over a 1 m sweep: no two scans are more than 1 m apart, but the path
  // between scan j and k is 0.25 (k - j) m, so scans more than 4 steps back expire.
  const auto position = [](size_t k) { return Sweep(k, 0.25, -2.0, -1.0); };
  FeedAndCheck(window, scanner, 20, position, [](size_t k) { return k < 4 ? 0 : k - 4; });
  window.Advance(Stamp(100000));  // the path does not grow with the clock
  EXPECT_EQ(window.num_scans(), 5u);
}

TEST(SlidingWindowExpiry, DistanceNeverExpiresAStandingSensor) {
  SlidingWindowConfig config = test::WindowConfig("distance");
  config.expiry.distance_m = 0.5;
  SlidingWindow window(config);
  RoomScanner scanner;
  FeedAndCheck(window, scanner, 15, Still, [](size_t) { return size_t{0}; });
}

DriftConfig HandDrift() {
  DriftConfig drift;
  drift.level = "test";
  drift.sigma_xy_mps = 0.1;
  drift.sigma_z_mps = 0.05;
  drift.sigma_yaw_radps = 0.01;
  drift.redraw_period_s = 2.0;
  return drift;
}

TEST(SlidingWindowExpiry, PredictedRelativeErrorMatchesTheDriftModelByHand) {
  const DriftConfig drift = HandDrift();
  // dt = 1 s < T = 2 s, path 1 m: (2 * 0.1^2 + 0.05^2) * 1 * 1 + 0.01^2 * 1 * 1 * 1^2 / 3
  //   = 0.0225 + 0.0000333.. -> sqrt = 0.150111
  EXPECT_NEAR(PredictedRelativeErrorM(drift, 1.0, 1.0), 0.1501110699893027, 1e-12);
  // dt = 4 s > T: dt * min(dt, T) = 8; 0.0225 * 8 + 0.0001 * 8 * 3^2 / 3 = 0.18 + 0.0024
  //   -> sqrt(0.1824) = 0.427083
  EXPECT_NEAR(PredictedRelativeErrorM(drift, 4.0, 3.0), 0.4270831300812525, 1e-12);
  // Translation only: sqrt(2 * 0.1^2 * 1.5 * 1.5) = 0.212132.
  DriftConfig xy;
  xy.level = "xy";
  xy.sigma_xy_mps = 0.1;
  xy.redraw_period_s = 2.0;
  EXPECT_NEAR(PredictedRelativeErrorM(xy, 1.5, 7.0), 0.21213203435596426, 1e-12);
  // No time, no error; a negative interval counts as none.
  EXPECT_EQ(PredictedRelativeErrorM(drift, 0.0, 0.0), 0.0);
  EXPECT_EQ(PredictedRelativeErrorM(drift, -1.0, 0.0), 0.0);
  // No drift, no error however far.
  EXPECT_EQ(PredictedRelativeErrorM(DriftConfig{}, 100.0, 100.0), 0.0);
}

// A standing sensor with only the x/y velocity bias: error(dt) = sqrt(0.02 * dt * min(dt, 2)).
SlidingWindowConfig XyDriftWindow(double uncertainty_m) {
  SlidingWindowConfig config = test::WindowConfig("uncertainty");
  config.drift.level = "xy";
  config.drift.sigma_xy_mps = 0.1;
  config.drift.redraw_period_s = 2.0;
  config.expiry.uncertainty_m = uncertainty_m;
  return config;
}

TEST(SlidingWindowExpiry, UncertaintyWithinOneRedrawPeriod) {
  // dt < T: 0.1414 dt > 0.2 for dt > 1.414 s, so scans up to 1.4 s old stay (15 scans).
  SlidingWindow window(XyDriftWindow(0.2));
  RoomScanner scanner;
  FeedAndCheck(window, scanner, 30, Still, [](size_t k) { return k < 14 ? 0 : k - 14; });
  // The clock alone: at 2.9 s + 1 s the scans from 2.5 s on stay.
  window.Advance(Stamp(39));
  EXPECT_EQ(window.oldest_stamp(), Stamp(25));
  EXPECT_EQ(window.num_scans(), 5u);
}

TEST(SlidingWindowExpiry, UncertaintyBeyondTheRedrawPeriod) {
  // dt > T: sqrt(0.04 dt) > 0.41 for dt > 4.2025 s, so scans up to 4.2 s old stay (43 scans).
  SlidingWindow window(XyDriftWindow(0.41));
  RoomScanner scanner;
  FeedAndCheck(window, scanner, 60, Still, [](size_t k) { return k < 42 ? 0 : k - 42; });
}

TEST(SlidingWindowExpiry, UncertaintyOfTheYawBiasGrowsWithThePath) {
  SlidingWindowConfig config = test::WindowConfig("uncertainty");
  config.drift.level = "yaw";
  config.drift.sigma_yaw_radps = 0.01;
  config.drift.redraw_period_s = 100.0;
  config.expiry.uncertainty_m = 0.01;
  // At 1 m/s, n scans back: 0.01 * (0.1 n)^2 / sqrt(3) = 0.00976 (n = 13), 0.01132 (n = 14).
  SlidingWindow window(config);
  RoomScanner scanner;
  const auto position = [](size_t k) { return Sweep(k, 0.1, -3.0, 0.0); };
  FeedAndCheck(window, scanner, 40, position, [](size_t k) { return k < 13 ? 0 : k - 13; });
  // Standing still, the yaw bias moves nothing: the same scans never expire.
  SlidingWindow standing(config);
  FeedAndCheck(standing, scanner, 20, Still, [](size_t) { return size_t{0}; });
}

TEST(SlidingWindowExpiry, MaxScansCapsEveryPolicy) {
  for (const char* policy : {"time", "distance"}) {
    SCOPED_TRACE(policy);
    SlidingWindowConfig config = test::WindowConfig(policy);
    config.expiry.time_s = 100.0;
    config.expiry.distance_m = 100.0;
    config.max_scans = 7;
    SlidingWindow window(config);
    RoomScanner scanner;
    const auto position = [](size_t k) { return Sweep(k, 0.1, -3.0, 0.0); };
    FeedAndCheck(window, scanner, 20, position, [](size_t k) { return k < 6 ? 0 : k - 6; });
    EXPECT_EQ(window.stats().peak_scans, 7u);
  }
}

}  // namespace
}  // namespace glocal::sliding_window
