// The window's ESDF and its change reports: updates honour esdf_period_s, the ESDF always has
// exactly the TSDF's blocks after an update, and TakeTsdfChanges / TakeEsdfChanges report every
// block that changed or was freed since the last call, and nothing when nothing changed.

#include <algorithm>
#include <cstddef>
#include <map>
#include <vector>

#include <gtest/gtest.h>

#include "glocal/sliding_window/sliding_window.h"
#include "test_support.h"

namespace glocal::sliding_window {
namespace {

using voxel::BlockIndex;

SimTime At(double s) { return SimTime::FromSeconds(s); }

bool Contains(const std::vector<BlockIndex>& sorted, const BlockIndex& b) {
  return std::binary_search(sorted.begin(), sorted.end(), b, voxel::IndexLess);
}

template <class Layer>
std::vector<BlockIndex> Missing(const std::vector<BlockIndex>& before, const Layer& layer) {
  std::vector<BlockIndex> out;
  for (const BlockIndex& b : before) {
    if (layer.Find(b) == nullptr) out.push_back(b);
  }
  return out;
}

// Checks a change report against snapshots of the layer before and after: every block that is
// new or whose voxels differ is reported changed, every block that is gone is reported removed,
// no block that exists is reported removed and no reported change is missing.
template <class Layer>
void ExpectChanges(const BlockChanges& changes, const Layer& before, const Layer& after) {
  EXPECT_TRUE(std::is_sorted(changes.changed.begin(), changes.changed.end(), voxel::IndexLess));
  EXPECT_TRUE(std::is_sorted(changes.removed.begin(), changes.removed.end(), voxel::IndexLess));
  for (const BlockIndex& b : after.SortedBlocks()) {
    const auto* old = before.Find(b);
    const bool differs = old == nullptr || old->voxels() != after.Find(b)->voxels();
    if (differs) {
      EXPECT_TRUE(Contains(changes.changed, b)) << "(" << b.transpose() << ")";
    }
    EXPECT_FALSE(Contains(changes.removed, b)) << "(" << b.transpose() << ")";
  }
  for (const BlockIndex& b : changes.changed) EXPECT_NE(after.Find(b), nullptr);
  // A block created and freed again between two reports may be reported removed too.
  for (const BlockIndex& b : Missing(before.SortedBlocks(), after)) {
    EXPECT_TRUE(Contains(changes.removed, b)) << "(" << b.transpose() << ")";
  }
}

TEST(SlidingWindowEsdf, UpdatesHonourTheEsdfPeriod) {
  SlidingWindowConfig config = test::WindowConfig("time");
  config.esdf_period_s = 0.5;
  SlidingWindow window(config);
  EXPECT_TRUE(window.EsdfDue(At(0.0)));  // never computed
  (void)window.UpdateEsdf(At(1.0));
  EXPECT_FALSE(window.EsdfDue(At(1.0)));
  EXPECT_FALSE(window.EsdfDue(At(1.49)));
  EXPECT_TRUE(window.EsdfDue(At(1.5)));
  EXPECT_TRUE(window.EsdfDue(At(7.0)));
  (void)window.UpdateEsdf(At(1.5));
  EXPECT_FALSE(window.EsdfDue(At(1.9)));
  EXPECT_TRUE(window.EsdfDue(At(2.0)));
  EXPECT_EQ(window.stats().esdf_updates, 2u);
}

TEST(SlidingWindowEsdf, EsdfHasTheTsdfBlocksAndChangesAreReportedUntilTheWindowEmpties) {
  SlidingWindowConfig config = test::WindowConfig("time");
  config.expiry.time_s = 1.0;
  SlidingWindow window(config);
  EXPECT_TRUE(window.TakeTsdfChanges().empty());
  EXPECT_TRUE(window.TakeEsdfChanges().empty());

  test::RoomScanner scanner;
  for (int k = 0; k < 5; ++k) {
    const Transform T_O_S = scanner.SensorPose(Vector3(-2.0 + 0.2 * k, 0.5, 0.0), 0.4 * k);
    ASSERT_TRUE(window.AddScan(At(0.1 * k), T_O_S, scanner.Scan(T_O_S)).ok());
  }
  // Every block of the new map is reported changed.
  const voxel::TsdfLayer tsdf_0 = window.tsdf();
  ASSERT_FALSE(tsdf_0.empty());
  const BlockChanges tsdf_changes = window.TakeTsdfChanges();
  EXPECT_EQ(tsdf_changes.changed, tsdf_0.SortedBlocks());
  EXPECT_TRUE(tsdf_changes.removed.empty());
  EXPECT_TRUE(window.TakeTsdfChanges().empty()) << "taken once";

  const voxel::EsdfUpdate& update = window.UpdateEsdf(At(0.5));
  EXPECT_EQ(window.esdf().SortedBlocks(), tsdf_0.SortedBlocks());
  EXPECT_EQ(update.changed, tsdf_0.SortedBlocks());
  const voxel::EsdfLayer esdf_0 = window.esdf();
  const BlockChanges esdf_changes = window.TakeEsdfChanges();
  EXPECT_EQ(esdf_changes.changed, esdf_0.SortedBlocks());
  EXPECT_TRUE(esdf_changes.removed.empty());
  EXPECT_TRUE(window.TakeEsdfChanges().empty()) << "taken once";

  // Nothing changed: a clock that expires nothing, and an ESDF update of the same TSDF.
  window.Advance(At(0.6));
  EXPECT_TRUE(window.TakeTsdfChanges().empty());
  const voxel::EsdfUpdate& same = window.UpdateEsdf(At(1.0));
  EXPECT_TRUE(same.changed.empty());
  EXPECT_TRUE(same.removed.empty());
  EXPECT_TRUE(window.TakeEsdfChanges().empty());

  // Everything expires: every block is freed and reported removed, in both layers.
  window.Advance(At(10.0));
  ASSERT_EQ(window.num_scans(), 0u);
  EXPECT_TRUE(window.tsdf().empty());
  const BlockChanges tsdf_gone = window.TakeTsdfChanges();
  EXPECT_TRUE(tsdf_gone.changed.empty());
  EXPECT_EQ(tsdf_gone.removed, tsdf_0.SortedBlocks());
  const voxel::EsdfUpdate& gone = window.UpdateEsdf(At(10.0));
  EXPECT_TRUE(window.esdf().empty());
  EXPECT_EQ(gone.removed, esdf_0.SortedBlocks());
  const BlockChanges esdf_gone = window.TakeEsdfChanges();
  EXPECT_TRUE(esdf_gone.changed.empty());
  EXPECT_EQ(esdf_gone.removed, esdf_0.SortedBlocks());
}

TEST(SlidingWindowEsdf, ChangesOfAMovingWindowMatchTheLayers) {
  SlidingWindowConfig config = test::WindowConfig("count");
  config.expiry.count = 10;
  SlidingWindow window(config);
  // Every third scan of 18 s: the window (3 s) moves on along ~15 m of route.
  std::vector<test::RecordedScan> scans;
  ASSERT_NO_FATAL_FAILURE(scans = test::RecordMazeRoute(18.0, 3));
  ASSERT_EQ(scans.size(), 61u);

  voxel::TsdfLayer tsdf_before(config.layer);
  voxel::EsdfLayer esdf_before(config.layer);
  size_t removed_tsdf = 0, removed_esdf = 0;
  for (size_t k = 0; k < scans.size(); ++k) {
    ASSERT_TRUE(window.AddScan(scans[k].stamp, scans[k].T_O_S, scans[k].points_S).ok());
    if (k % 15 != 14) continue;
    SCOPED_TRACE(k);
    const BlockChanges tsdf_changes = window.TakeTsdfChanges();
    ExpectChanges(tsdf_changes, tsdf_before, window.tsdf());
    removed_tsdf += tsdf_changes.removed.size();
    tsdf_before = window.tsdf();

    ASSERT_TRUE(window.EsdfDue(scans[k].stamp));
    const voxel::EsdfUpdate& update = window.UpdateEsdf(scans[k].stamp);
    EXPECT_EQ(window.esdf().SortedBlocks(), window.tsdf().SortedBlocks());
    EXPECT_EQ(update.removed, Missing(esdf_before.SortedBlocks(), window.esdf()));
    const BlockChanges esdf_changes = window.TakeEsdfChanges();
    ExpectChanges(esdf_changes, esdf_before, window.esdf());
    removed_esdf += esdf_changes.removed.size();
    esdf_before = window.esdf();
  }
  // The window moved on: blocks were freed along the way, and reported.
  EXPECT_GT(removed_tsdf, 0u);
  EXPECT_GT(removed_esdf, 0u);
  EXPECT_GE(window.stats().esdf_updates, 4u);
}

}  // namespace
}  // namespace glocal::sliding_window
