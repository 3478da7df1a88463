// Submap cutting: every submap_period_s the window is emitted as a frozen submap, in a frame
// translated from the odometry by whole blocks to the middle scan, with the window's TSDF
// renumbered (never resampled) and its scans' stamps and poses.

#include <cmath>
#include <cstddef>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "glocal/sliding_window/sliding_window.h"
#include "test_support.h"

namespace glocal::sliding_window {
namespace {

bool SameTransform(const Transform& a, const Transform& b) {
  return (a.matrix().array() == b.matrix().array()).all();
}

struct Cut {
  Submap submap;
  voxel::TsdfLayer window_tsdf;  // the window's TSDF when it was cut
  voxel::BlockIndex shift;       // window block = submap block + shift
};

TEST(SlidingWindowSubmaps, CutEveryPeriodAsIndependentCopiesOfTheWindow) {
  SlidingWindowConfig config = test::WindowConfig("time");
  config.expiry.time_s = 4.0;
  config.submap_period_s = 3.0;
  SlidingWindow window(config);
  const voxel::Grid& grid = window.tsdf().grid();
  const double block_m = grid.block_size();

  std::vector<test::RecordedScan> scans;
  std::vector<Cut> cuts;
  ASSERT_NO_FATAL_FAILURE(test::FlyMazeRoute(13.0, [&](const sensing::ScanSample& s) {
    scans.push_back({s.stamp, s.T_O_S, s.points_S});
    ASSERT_TRUE(window.AddScan(s.stamp, s.T_O_S, s.points_S).ok());
    std::optional<Submap> submap = window.CutSubmapIfDue(s.stamp);
    // Scans start at 0 s: cuts at 3, 6, 9 and 12 s, nowhere else.
    const int64_t ms = s.stamp.nanoseconds() / 1'000'000;
    const bool due = ms > 0 && ms % 3000 == 0;
    ASSERT_EQ(submap.has_value(), due) << "at " << s.stamp.seconds() << " s";
    if (!submap) return;
    // Asking again at the same time gives nothing: the period starts anew at each cut.
    ASSERT_FALSE(window.CutSubmapIfDue(s.stamp).has_value());

    EXPECT_EQ(submap->id, cuts.size());
    EXPECT_EQ(submap->start, *window.oldest_stamp());
    EXPECT_EQ(submap->end, *window.newest_stamp());
    EXPECT_EQ(submap->end, s.stamp);
    // The scans are the window's, oldest first.
    size_t first = 0;
    while (scans[first].stamp < submap->start) ++first;
    ASSERT_EQ(submap->scan_stamps.size(), scans.size() - first);
    ASSERT_EQ(submap->T_O_S.size(), scans.size() - first);
    ASSERT_EQ(submap->scan_stamps.size(), window.num_scans());
    for (size_t i = first; i < scans.size(); ++i) {
      EXPECT_EQ(submap->scan_stamps[i - first], scans[i].stamp);
      EXPECT_TRUE(SameTransform(submap->T_O_S[i - first], scans[i].T_O_S)) << i;
    }
    // Gravity aligned, no yaw, a whole number of blocks, in the block of the middle scan.
    EXPECT_EQ(submap->T_O_M.yaw(), 0.0);
    const Vector3 t = submap->T_O_M.position();
    const Vector3 in_blocks = t / block_m;
    const voxel::BlockIndex shift = in_blocks.array().round().cast<int32_t>();
    EXPECT_LT((in_blocks - shift.cast<double>()).cwiseAbs().maxCoeff(), 1e-9) << t.transpose();
    const Vector3 middle = submap->T_O_S[submap->T_O_S.size() / 2].translation();
    const Vector3 offset = middle - t;
    EXPECT_GE(offset.minCoeff(), -1e-9) << offset.transpose();
    EXPECT_LT(offset.maxCoeff(), block_m + 1e-9) << offset.transpose();
    // The window's TSDF, voxel for voxel, blocks renumbered into M.
    EXPECT_TRUE(test::SameTsdf(window.tsdf(), submap->tsdf, shift));
    EXPECT_EQ(submap->tsdf.grid().voxel_size(), grid.voxel_size());
    cuts.push_back({std::move(*submap), window.tsdf(), shift});
  }));
  ASSERT_EQ(cuts.size(), 4u);
  EXPECT_EQ(window.stats().submaps, 4u);
  EXPECT_EQ(cuts[0].submap.start, SimTime::Zero());
  EXPECT_EQ(cuts[1].submap.start, SimTime::FromSeconds(2.0));

  // Later scans changed the window but none of the submaps cut before them.
  for (const Cut& cut : cuts) {
    SCOPED_TRACE(cut.submap.id);
    EXPECT_TRUE(test::SameTsdf(cut.window_tsdf, cut.submap.tsdf, cut.shift));
    EXPECT_FALSE(test::SameTsdf(window.tsdf(), cut.submap.tsdf, cut.shift));
  }
}

TEST(SlidingWindowSubmaps, FirstPeriodStartsAtTheFirstScanAndEmptyWindowsAreNotCut) {
  SlidingWindowConfig config = test::WindowConfig("time");
  config.expiry.time_s = 1.0;
  config.submap_period_s = 3.0;
  SlidingWindow window(config);
  EXPECT_FALSE(window.CutSubmapIfDue(SimTime::FromSeconds(100.0)).has_value());

  test::RoomScanner scanner;
  const Transform T_O_S = scanner.SensorPose(Vector3(-1.0, 0.5, 0.0), 0.3);
  const std::vector<Eigen::Vector3f> points = scanner.Scan(T_O_S);
  ASSERT_TRUE(window.AddScan(SimTime::FromSeconds(0.5), T_O_S, points).ok());
  EXPECT_FALSE(window.CutSubmapIfDue(SimTime::FromSeconds(3.4)).has_value());
  ASSERT_TRUE(window.AddScan(SimTime::FromSeconds(3.0), T_O_S, points).ok());
  const std::optional<Submap> first = window.CutSubmapIfDue(SimTime::FromSeconds(3.5));
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->id, 0u);
  EXPECT_EQ(first->scan_stamps, std::vector<SimTime>{SimTime::FromSeconds(3.0)});

  // The window empties by the clock: no submap of nothing, however long since the last cut.
  window.Advance(SimTime::FromSeconds(10.0));
  ASSERT_EQ(window.num_scans(), 0u);
  EXPECT_FALSE(window.CutSubmapIfDue(SimTime::FromSeconds(10.0)).has_value());
  // The next scan is cut at once into submap 1: the period since the last cut is long over.
  ASSERT_TRUE(window.AddScan(SimTime::FromSeconds(10.0), T_O_S, points).ok());
  const std::optional<Submap> second = window.CutSubmapIfDue(SimTime::FromSeconds(10.0));
  ASSERT_TRUE(second.has_value());
  EXPECT_EQ(second->id, 1u);
  EXPECT_TRUE(test::SameTsdf(window.tsdf(), second->tsdf,
                             (second->T_O_M.position() / window.tsdf().grid().block_size())
                                 .array()
                                 .round()
                                 .cast<int32_t>()));
}

}  // namespace
}  // namespace glocal::sliding_window
