// Memory bound over a long flight: two minutes along the maze's route with the paper's 10 s
// window. The window's blocks and scans stop growing once the window is full, although the
// mapped route keeps growing, and nothing far from the recent trajectory survives.

#include <algorithm>
#include <cstddef>
#include <limits>
#include <unordered_set>
#include <vector>

#include <gtest/gtest.h>

#include "glocal/sliding_window/sliding_window.h"
#include "test_support.h"

namespace glocal::sliding_window {
namespace {

constexpr double kFlightS = 120.0;
constexpr double kWarmUpS = 20.0;
constexpr double kRecentS = 10.0;
constexpr double kFarM = 25.0;

TEST(SlidingWindowMemory, BlocksAndScansStayBoundedOverATwoMinuteFlight) {
  // The paper's 10 s window and 3.2 m blocks, at 0.4 m voxels: blocks come and go as at 0.2 m
  // (the same rays touch them), at an eighth of the voxel updates.
  SlidingWindowConfig config = test::WindowConfig("time");  // time_s 10
  config.layer.voxel_size_m = 0.4;
  config.layer.voxels_per_side = 8;
  SlidingWindow window(config);
  const voxel::Grid& grid = window.tsdf().grid();

  struct Sample {
    double t_s;
    Vector3 position;
  };
  std::vector<Sample> trajectory;
  std::unordered_set<voxel::BlockIndex, voxel::IndexHash> ever;
  size_t warm_up_peak_blocks = 0, late_peak_blocks = 0;
  size_t warm_up_peak_scans = 0, late_peak_scans = 0;
  double path_m = 0.0, warm_up_path_m = 0.0;
  ASSERT_NO_FATAL_FAILURE(test::FlyMazeRoute(kFlightS, [&](const sensing::ScanSample& scan) {
    ASSERT_TRUE(window.AddScan(scan.stamp, scan.T_O_S, scan.points_S).ok());
    const double t = scan.stamp.seconds();
    const Vector3 p = scan.T_O_S.translation();
    if (!trajectory.empty()) path_m += (p - trajectory.back().position).norm();
    trajectory.push_back({t, p});
    for (const voxel::BlockIndex& b : window.TakeTsdfChanges().changed) ever.insert(b);
    const size_t blocks = window.tsdf().num_blocks();
    if (t <= kWarmUpS) {
      warm_up_peak_blocks = std::max(warm_up_peak_blocks, blocks);
      warm_up_peak_scans = std::max(warm_up_peak_scans, window.num_scans());
      warm_up_path_m = path_m;
    } else {
      late_peak_blocks = std::max(late_peak_blocks, blocks);
      late_peak_scans = std::max(late_peak_scans, window.num_scans());
    }
  }));
  ASSERT_EQ(trajectory.size(), 1201u);

  // 10 s at 10 Hz, both ends included.
  EXPECT_EQ(warm_up_peak_scans, 101u);
  EXPECT_EQ(late_peak_scans, 101u);
  EXPECT_EQ(window.num_scans(), 101u);
  EXPECT_EQ(window.stats().peak_scans, 101u);
  EXPECT_LE(static_cast<double>(late_peak_blocks), 1.3 * static_cast<double>(warm_up_peak_blocks))
      << "peak " << warm_up_peak_blocks << " blocks in the first " << kWarmUpS << " s, "
      << late_peak_blocks << " after";
  EXPECT_EQ(window.stats().peak_blocks, std::max(warm_up_peak_blocks, late_peak_blocks));
  // Meanwhile the route kept growing: most of the path, and of the blocks ever mapped, came
  // after the warm-up.
  EXPECT_GT(path_m - warm_up_path_m, 3.0 * warm_up_path_m) << path_m << " m in all";
  EXPECT_GT(ever.size(), 2 * late_peak_blocks) << ever.size() << " blocks ever mapped";

  // Every block left lies within kFarM of a sensor position of the last kRecentS.
  const double t_end = trajectory.back().t_s;
  size_t far_blocks = 0;
  for (const voxel::BlockIndex& b : window.tsdf().SortedBlocks()) {
    const Vector3 centre = grid.BlockOrigin(b) + Vector3::Constant(0.5 * grid.block_size());
    double nearest = std::numeric_limits<double>::infinity();
    for (const Sample& s : trajectory) {
      if (s.t_s >= t_end - kRecentS) nearest = std::min(nearest, (centre - s.position).norm());
    }
    if (nearest > kFarM) ++far_blocks;
  }
  EXPECT_EQ(far_blocks, 0u);
  RecordProperty("warm_up_peak_blocks", static_cast<int>(warm_up_peak_blocks));
  RecordProperty("late_peak_blocks", static_cast<int>(late_peak_blocks));
  RecordProperty("blocks_ever", static_cast<int>(ever.size()));
  RecordProperty("path_mm", static_cast<int>(path_m * 1000.0));
  RecordProperty("warm_up_path_mm", static_cast<int>(warm_up_path_m * 1000.0));
}

}  // namespace
}  // namespace glocal::sliding_window
