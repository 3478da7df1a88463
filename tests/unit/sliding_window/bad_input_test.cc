// Bad input: non-finite points are dropped and counted; scans with an unusable pose or a stamp
// that is not after the newest scan's are rejected with a reason, counted, and leave the window
// exactly as it was.

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "glocal/sliding_window/sliding_window.h"
#include "test_support.h"

namespace glocal::sliding_window {
namespace {

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

SimTime At(double s) { return SimTime::FromSeconds(s); }

class SlidingWindowBadInput : public ::testing::Test {
 protected:
  SlidingWindowBadInput()
      : pose_a_(scanner_.SensorPose(Vector3(-1.0, 0.5, 0.0), 0.2)),
        pose_b_(scanner_.SensorPose(Vector3(-2.0, -1.0, 0.0), 1.7)),
        points_a_(scanner_.Scan(pose_a_)),
        points_b_(scanner_.Scan(pose_b_)) {}

  // Expects `status` to be a rejection that left `window` as `before` was (TSDF, scans, no
  // pending changes), and its reason to contain `reason`.
  void ExpectRejectedAndUnchanged(const Status& status, SlidingWindow& window,
                                  const voxel::TsdfLayer& before, size_t scans,
                                  const std::string& reason) {
    EXPECT_FALSE(status.ok());
    EXPECT_NE(status.reason().find(reason), std::string::npos) << status.reason();
    EXPECT_EQ(window.num_scans(), scans);
    EXPECT_TRUE(test::SameTsdf(window.tsdf(), before));
    EXPECT_TRUE(window.TakeTsdfChanges().empty());
  }

  test::RoomScanner scanner_;
  Transform pose_a_;
  Transform pose_b_;
  std::vector<Eigen::Vector3f> points_a_;
  std::vector<Eigen::Vector3f> points_b_;
};

TEST_F(SlidingWindowBadInput, NonFinitePointsAreDroppedAndCounted) {
  ASSERT_GT(points_a_.size(), 1000u);
  std::vector<Eigen::Vector3f> dirty = points_a_;
  dirty.insert(dirty.begin(), Eigen::Vector3f(kNan, 1.0f, 0.0f));
  dirty.insert(dirty.begin() + 100, Eigen::Vector3f(2.0f, kInf, 0.0f));
  dirty.insert(dirty.begin() + 500, Eigen::Vector3f(-kInf, -kInf, -kInf));
  dirty.insert(dirty.begin() + 700, Eigen::Vector3f(3.0f, 0.0f, kNan));
  dirty.push_back(Eigen::Vector3f(kNan, kNan, kNan));

  SlidingWindow clean(test::WindowConfig("time"));
  SlidingWindow window(test::WindowConfig("time"));
  ASSERT_TRUE(clean.AddScan(At(0.0), pose_a_, points_a_).ok());
  ASSERT_TRUE(window.AddScan(At(0.0), pose_a_, dirty).ok());
  EXPECT_EQ(clean.stats().points_non_finite, 0u);
  EXPECT_EQ(window.stats().points_non_finite, 5u);
  EXPECT_EQ(window.stats().scans_integrated, 1u);
  // The finite points were integrated as if the others had never been there.
  EXPECT_FALSE(window.tsdf().empty());
  EXPECT_TRUE(test::SameTsdf(window.tsdf(), clean.tsdf()));
}

TEST_F(SlidingWindowBadInput, NonFiniteAndNonRigidPosesAreRejected) {
  SlidingWindow window(test::WindowConfig("time"));
  ASSERT_TRUE(window.AddScan(At(0.0), pose_a_, points_a_).ok());
  (void)window.TakeTsdfChanges();
  const voxel::TsdfLayer before = window.tsdf();

  Transform nan_translation = pose_b_;
  nan_translation.translation().x() = std::numeric_limits<double>::quiet_NaN();
  ExpectRejectedAndUnchanged(window.AddScan(At(0.1), nan_translation, points_b_), window, before, 1,
                             "non-finite");
  Transform nan_rotation = pose_b_;
  nan_rotation.linear()(1, 2) = std::numeric_limits<double>::quiet_NaN();
  ExpectRejectedAndUnchanged(window.AddScan(At(0.1), nan_rotation, points_b_), window, before, 1,
                             "non-finite");
  Transform infinite = pose_b_;
  infinite.translation().z() = std::numeric_limits<double>::infinity();
  ExpectRejectedAndUnchanged(window.AddScan(At(0.1), infinite, points_b_), window, before, 1,
                             "non-finite");
  EXPECT_EQ(window.stats().scans_rejected_bad_pose, 3u);

  Transform scaled = pose_b_;
  scaled.linear() *= 1.01;
  ExpectRejectedAndUnchanged(window.AddScan(At(0.1), scaled, points_b_), window, before, 1,
                             "rigid");
  Transform sheared = pose_b_;
  sheared.linear()(0, 1) += 0.05;
  ExpectRejectedAndUnchanged(window.AddScan(At(0.1), sheared, points_b_), window, before, 1,
                             "rigid");
  Transform mirrored = pose_b_;
  mirrored.linear().col(2) *= -1.0;
  ExpectRejectedAndUnchanged(window.AddScan(At(0.1), mirrored, points_b_), window, before, 1,
                             "rigid");
  EXPECT_EQ(window.stats().scans_rejected_bad_pose, 6u);
  EXPECT_EQ(window.stats().scans_rejected_stale, 0u);
  EXPECT_EQ(window.stats().scans_integrated, 1u);

  // The rejections did not take the stamp: the good scan of 0.1 s is accepted.
  EXPECT_TRUE(window.AddScan(At(0.1), pose_b_, points_b_).ok());
  EXPECT_EQ(window.num_scans(), 2u);
  EXPECT_EQ(window.newest_stamp(), At(0.1));
}

TEST_F(SlidingWindowBadInput, DuplicateAndOutOfOrderStampsAreRejectedTheFirstOneWins) {
  SlidingWindow window(test::WindowConfig("time"));
  ASSERT_TRUE(window.AddScan(At(1.0), pose_a_, points_a_).ok());
  (void)window.TakeTsdfChanges();
  const voxel::TsdfLayer before = window.tsdf();

  // The same stamp again, with another pose and other points: the first one stays.
  ExpectRejectedAndUnchanged(window.AddScan(At(1.0), pose_b_, points_b_), window, before, 1,
                             "not after");
  EXPECT_EQ(window.stats().scans_rejected_stale, 1u);
  // Older than the newest scan.
  ExpectRejectedAndUnchanged(window.AddScan(At(0.5), pose_b_, points_b_), window, before, 1,
                             "not after");
  EXPECT_EQ(window.stats().scans_rejected_stale, 2u);
  EXPECT_EQ(window.stats().scans_rejected_bad_pose, 0u);
  EXPECT_EQ(window.stats().scans_integrated, 1u);
  EXPECT_EQ(window.oldest_stamp(), At(1.0));
  EXPECT_EQ(window.newest_stamp(), At(1.0));

  SlidingWindow only_first(test::WindowConfig("time"));
  ASSERT_TRUE(only_first.AddScan(At(1.0), pose_a_, points_a_).ok());
  EXPECT_TRUE(test::SameTsdf(window.tsdf(), only_first.tsdf()));

  // A newer scan is accepted again.
  EXPECT_TRUE(window.AddScan(At(1.1), pose_b_, points_b_).ok());
  EXPECT_EQ(window.num_scans(), 2u);
}

TEST_F(SlidingWindowBadInput, StaleStampsAreRejectedAfterTheWindowEmptied) {
  SlidingWindowConfig config = test::WindowConfig("time");
  config.expiry.time_s = 1.0;
  SlidingWindow window(config);
  ASSERT_TRUE(window.AddScan(At(1.0), pose_a_, points_a_).ok());
  window.Advance(At(5.0));
  ASSERT_EQ(window.num_scans(), 0u);
  ASSERT_TRUE(window.tsdf().empty());
  (void)window.TakeTsdfChanges();

  // Had these been taken, the window would hold data older than its own time_s.
  const voxel::TsdfLayer empty(config.layer);
  ExpectRejectedAndUnchanged(window.AddScan(At(1.0), pose_b_, points_b_), window, empty, 0,
                             "not after");
  ExpectRejectedAndUnchanged(window.AddScan(At(0.5), pose_b_, points_b_), window, empty, 0,
                             "not after");
  EXPECT_EQ(window.stats().scans_rejected_stale, 2u);
  EXPECT_TRUE(window.AddScan(At(5.0), pose_b_, points_b_).ok());
  EXPECT_EQ(window.num_scans(), 1u);
}

}  // namespace
}  // namespace glocal::sliding_window
