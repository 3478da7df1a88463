// Exactness at the window level: once a window of N scans has expired down to its last K, its
// TSDF is, bit for bit and block for block, the TSDF of a fresh layer that integrated only
// those K scans with the same integrator config. De-integration leaves no trace, whatever the
// policy that chose the scans.

#include <cstddef>
#include <string>
#include <unordered_set>
#include <vector>

#include <gtest/gtest.h>

#include "glocal/sliding_window/sliding_window.h"
#include "glocal/voxel/projective_integrator.h"
#include "test_support.h"

namespace glocal::sliding_window {
namespace {

// Every third scan of 24 s: 81 scans over ~20 m of route, so expiry frees blocks.
constexpr double kFlightS = 24.0;
constexpr size_t kEvery = 3;

class SlidingWindowExactness : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scans_ = new std::vector<test::RecordedScan>(test::RecordMazeRoute(kFlightS, kEvery));
  }
  static void TearDownTestSuite() {
    delete scans_;
    scans_ = nullptr;
  }

  // Feeds the whole flight; at each checkpoint compares the window with a fresh layer of the
  // scans it holds, and returns the index of the oldest scan held at each checkpoint.
  std::vector<size_t> FeedAndCompare(const SlidingWindowConfig& config,
                                     const std::vector<size_t>& checkpoints) {
    SlidingWindow window(config);
    const voxel::ProjectiveIntegrator integrator(config.integrator);
    std::unordered_set<voxel::BlockIndex, voxel::IndexHash> ever;
    std::vector<size_t> oldest;
    size_t next_checkpoint = 0;
    for (size_t k = 0; k < scans_->size(); ++k) {
      const test::RecordedScan& scan = (*scans_)[k];
      EXPECT_TRUE(window.AddScan(scan.stamp, scan.T_O_S, scan.points_S).ok());
      for (const voxel::BlockIndex& b : window.tsdf().SortedBlocks()) ever.insert(b);
      if (next_checkpoint == checkpoints.size() || k != checkpoints[next_checkpoint]) continue;
      ++next_checkpoint;

      size_t first = 0;
      while ((*scans_)[first].stamp < *window.oldest_stamp()) ++first;
      EXPECT_EQ(window.num_scans(), k - first + 1);
      EXPECT_GT(first, 0u) << "nothing expired by scan " << k;
      voxel::TsdfLayer fresh(config.layer);
      for (size_t i = first; i <= k; ++i) {
        (void)integrator.IntegrateScan((*scans_)[i].points_S, (*scans_)[i].T_O_S, fresh);
      }
      EXPECT_TRUE(test::SameTsdf(window.tsdf(), fresh)) << "window of scans " << first << ".." << k;
      oldest.push_back(first);
    }
    EXPECT_EQ(next_checkpoint, checkpoints.size());
    // The expired scans took blocks with them: the flight mapped more than the window holds.
    EXPECT_GT(ever.size(), window.tsdf().num_blocks() + 5);
    return oldest;
  }

  static std::vector<test::RecordedScan>* scans_;
};

std::vector<test::RecordedScan>* SlidingWindowExactness::scans_ = nullptr;

TEST_F(SlidingWindowExactness, CountWindowEqualsAFreshLayerOfItsScans) {
  ASSERT_EQ(scans_->size(), 81u);
  SlidingWindowConfig config = test::WindowConfig("count");
  config.expiry.count = 20;
  const std::vector<size_t> oldest = FeedAndCompare(config, {39, 80});
  EXPECT_EQ(oldest, (std::vector<size_t>{20, 61}));
}

TEST_F(SlidingWindowExactness, TimeWindowEqualsAFreshLayerOfItsScans) {
  ASSERT_EQ(scans_->size(), 81u);
  SlidingWindowConfig config = test::WindowConfig("time");
  config.expiry.time_s = 6.0;  // 21 scans 0.3 s apart: 6 s old still counts
  const std::vector<size_t> oldest = FeedAndCompare(config, {45, 80});
  EXPECT_EQ(oldest, (std::vector<size_t>{25, 60}));
}

TEST_F(SlidingWindowExactness, DistanceWindowEqualsAFreshLayerOfItsScans) {
  ASSERT_EQ(scans_->size(), 81u);
  SlidingWindowConfig config = test::WindowConfig("distance");
  config.expiry.distance_m = 5.0;
  const std::vector<size_t> checkpoints = {50, 80};
  const std::vector<size_t> oldest = FeedAndCompare(config, checkpoints);
  // The oldest scan held is the first one within 5 m of path of the newest.
  std::vector<double> path(scans_->size(), 0.0);
  for (size_t i = 1; i < scans_->size(); ++i) {
    path[i] = path[i - 1] +
              ((*scans_)[i].T_O_S.translation() - (*scans_)[i - 1].T_O_S.translation()).norm();
  }
  ASSERT_EQ(oldest.size(), checkpoints.size());
  for (size_t c = 0; c < checkpoints.size(); ++c) {
    size_t expected = 0;
    while (path[checkpoints[c]] - path[expected] > 5.0) ++expected;
    EXPECT_EQ(oldest[c], expected) << "checkpoint " << checkpoints[c];
  }
}

}  // namespace
}  // namespace glocal::sliding_window
