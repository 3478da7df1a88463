// The local area: exact merge / removal / re-merge of submaps around a moving window, the
// update record, failures that change nothing, and the "No Local Area" query giving the same
// answers as the merged layer.

#include "glocal/submaps/local_area.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <numbers>
#include <set>

#include "glocal/common/random.h"
#include "glocal/submaps/submap_query.h"
#include "test_support.h"

namespace glocal::submaps {
namespace {

// The maze submaps under their own ids, plus copies (id -> original) for stacked or far-away
// submaps.
struct Collection {
  const std::vector<ProcessedSubmap>& submaps = test::MazeSubmaps();
  std::map<uint32_t, uint32_t> copies;

  const ProcessedSubmap& at(uint32_t id) const {
    return id < submaps.size() ? submaps[id] : submaps[copies.at(id)];
  }
  SubmapLookup Lookup() const {
    return [this](uint32_t id) -> const ProcessedSubmap* {
      if (id < submaps.size()) return &submaps[id];
      auto it = copies.find(id);
      return it == copies.end() ? nullptr : &submaps[it->second];
    };
  }
};

std::map<uint32_t, Pose4Dof> PoseMap(const std::vector<Pose4Dof>& poses) {
  std::map<uint32_t, Pose4Dof> out;
  for (uint32_t id = 0; id < poses.size(); ++id) out.emplace(id, poses[id]);
  return out;
}

// Re-indexes every submap at its pose in `poses`.
void Reindex(voxel::SpatialIndex& index, const Collection& c,
             const std::map<uint32_t, Pose4Dof>& poses) {
  for (const auto& [id, pose] : poses) {
    if (index.Contains(id)) {
      index.Update(id, pose, c.at(id).grid(), c.at(id).ObservedBlocks());
    } else {
      index.Insert(id, pose, c.at(id).grid(), c.at(id).ObservedBlocks());
    }
  }
}

// A stand-in for the sliding window's allocated blocks: the O-frame blocks holding the centres
// of the given submaps' observed blocks.
std::vector<voxel::BlockIndex> WindowBlocks(const Collection& c,
                                            const std::map<uint32_t, Pose4Dof>& poses,
                                            const std::vector<uint32_t>& ids) {
  std::vector<voxel::BlockIndex> out;
  for (uint32_t id : ids) {
    const ProcessedSubmap& s = c.at(id);
    const voxel::Grid& g = s.grid();
    for (const auto& [block, bits] : s.observed) {
      const Eigen::Vector3d centre = g.BlockOrigin(block).array() + 0.5 * g.block_size();
      out.push_back(g.BlockOfPoint(poses.at(id) * centre));
    }
  }
  std::sort(out.begin(), out.end(), voxel::IndexLess);
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

bool SameBlock(const voxel::TsdfBlock& a, const voxel::TsdfBlock& b) {
  return a.used == b.used && a.voxels() == b.voxels();
}

void ExpectSameLayer(const voxel::TsdfLayer& actual, const voxel::TsdfLayer& expected) {
  const std::vector<voxel::BlockIndex> blocks = actual.SortedBlocks();
  ASSERT_EQ(blocks, expected.SortedBlocks());
  for (const voxel::BlockIndex& b : blocks) {
    ASSERT_TRUE(SameBlock(*actual.Find(b), *expected.Find(b))) << "block " << b.transpose();
  }
}

const voxel::LayerConfig& MazeLayer() { return test::MazeSubmaps()[0].submap.tsdf.config(); }

Pose4Dof Nudged(const Pose4Dof& p, const Eigen::Vector3d& dp, double dyaw) {
  return Pose4Dof(p.position() + dp, p.yaw() + dyaw);
}

TEST(LocalArea, AnySequenceEqualsAFreshMergeOfTheCurrentSet) {
  // The 60 s flight stays in a ~30 m maze whose submaps all overlap, so ids 10..19 copy
  // submaps 0..9 into a second region 100 m away and rotated, where the window goes and leaves.
  Collection c;
  const uint32_t n = static_cast<uint32_t>(c.submaps.size());
  ASSERT_GE(n, 9u);
  for (uint32_t id = 0; id < n; ++id) c.copies.emplace(n + id, id);
  const Pose4Dof far(Eigen::Vector3d(100.0, 20.0, 1.0), 0.5);
  const auto with_far_copies = [&](const std::vector<Pose4Dof>& poses) {
    std::map<uint32_t, Pose4Dof> out = PoseMap(poses);
    for (uint32_t id = 0; id < n; ++id) out.emplace(n + id, far * poses[id]);
    return out;
  };
  const std::vector<Pose4Dof> truth = test::TruePoses(c.submaps);
  std::vector<std::map<uint32_t, Pose4Dof>> pose_sets;
  pose_sets.push_back(with_far_copies(truth));
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    pose_sets.push_back(with_far_copies(test::DriftedPoses(truth, 0.3, 0.05, 0.04, seed)));
  }
  // Set 4: set 1 nudged below the re-merge thresholds (5 cm, 0.5 degrees).
  std::map<uint32_t, Pose4Dof> nudged = pose_sets[1];
  for (auto& [id, pose] : nudged) {
    pose = Nudged(pose, {0.05, 0.0, 0.0}, 0.5 * std::numbers::pi / 180);
  }
  pose_sets.push_back(nudged);
  // Set 5: every pose 0.5 m and 5 degrees away from set 2's, so all merged ones move.
  std::map<uint32_t, Pose4Dof> shifted = pose_sets[2];
  for (auto& [id, pose] : shifted) pose = Nudged(pose, {0.0, 0.5, 0.0}, 5 * std::numbers::pi / 180);
  pose_sets.push_back(shifted);

  struct Step {
    std::vector<uint32_t> window;  // the submaps whose blocks make up the window
    size_t poses;
  };
  const std::vector<Step> steps = {{{2, 3}, 0},     {{3, 4}, 1}, {{4, 5}, 4}, {{n + 3, n + 4}, 2},
                                   {{6, n + 7}, 3}, {{5, 6}, 0}, {{7, 8}, 2}, {{7, 8}, 5}};
  voxel::SpatialIndex index(voxel::SpatialIndexConfig{});
  LocalArea area(MazeLayer(), LocalAreaConfig{});
  ASSERT_GT(LocalAreaConfig{}.threads, 1);
  LocalAreaConfig one_thread;
  one_thread.threads = 1;
  LocalArea serial(MazeLayer(), one_thread);  // the same steps on one thread
  size_t integrated = 0, deintegrated = 0, reintegrated = 0, kept_old_pose = 0;
  for (size_t k = 0; k < steps.size(); ++k) {
    SCOPED_TRACE("step " + std::to_string(k));
    const std::map<uint32_t, Pose4Dof>& poses = pose_sets[steps[k].poses];
    Reindex(index, c, poses);
    const std::vector<voxel::BlockIndex> window = WindowBlocks(c, poses, steps[k].window);
    const voxel::TsdfLayer before = area.layer();
    const Result<LocalAreaUpdate> update = area.Update(window, poses, c.Lookup(), index);
    ASSERT_TRUE(update.ok()) << update.reason();
    const Result<LocalAreaUpdate> serial_update = serial.Update(window, poses, c.Lookup(), index);
    ASSERT_TRUE(serial_update.ok()) << serial_update.reason();
    EXPECT_EQ(update->changed_blocks, serial_update->changed_blocks);
    EXPECT_EQ(update->removed_blocks, serial_update->removed_blocks);
    ExpectSameLayer(area.layer(), serial.layer());
    integrated += update->integrated.size();
    deintegrated += update->deintegrated.size();
    reintegrated += update->reintegrated.size();

    // The merged set is the overlap set; each kept its pose only if it moved too little.
    const std::vector<uint32_t> overlap = area.OverlapSet(window, index);
    ASSERT_FALSE(overlap.empty());
    std::vector<uint32_t> merged_ids;
    for (const auto& [id, pose] : area.merged_poses()) {
      merged_ids.push_back(id);
      const Pose4Dof& now = poses.at(id);
      if ((now.position() - pose.position()).norm() == 0.0 && now.yaw() == pose.yaw()) continue;
      ++kept_old_pose;
      EXPECT_LE((now.position() - pose.position()).norm(), 0.2) << "submap " << id;
      EXPECT_LE(std::abs(WrapAngle(now.yaw() - pose.yaw())), 3.0 * std::numbers::pi / 180);
    }
    EXPECT_EQ(merged_ids, overlap);

    // The record names every block that changed.
    std::set<voxel::BlockIndex, decltype(&voxel::IndexLess)> reported(&voxel::IndexLess);
    for (const voxel::BlockIndex& b : update->changed_blocks) {
      EXPECT_NE(area.layer().Find(b), nullptr);
      reported.insert(b);
    }
    for (const voxel::BlockIndex& b : update->removed_blocks) {
      EXPECT_EQ(area.layer().Find(b), nullptr);
      EXPECT_NE(before.Find(b), nullptr);
      reported.insert(b);
    }
    EXPECT_TRUE(std::is_sorted(update->changed_blocks.begin(), update->changed_blocks.end(),
                               voxel::IndexLess));
    area.layer().ForEachBlock([&](const voxel::TsdfBlock& b) {
      const voxel::TsdfBlock* old = before.Find(b.index());
      if (old == nullptr || !SameBlock(*old, b)) {
        EXPECT_TRUE(reported.contains(b.index()));
      }
    });
    before.ForEachBlock([&](const voxel::TsdfBlock& b) {
      if (area.layer().Find(b.index()) == nullptr) {
        EXPECT_TRUE(reported.contains(b.index()));
      }
    });

    // Exactness: a fresh local area merging the same set once at the same poses.
    LocalArea fresh(MazeLayer(), LocalAreaConfig{});
    ASSERT_TRUE(fresh.Update(window, area.merged_poses(), c.Lookup(), index).ok());
    ExpectSameLayer(area.layer(), fresh.layer());
  }
  EXPECT_GT(integrated, 0u);
  EXPECT_GT(deintegrated, 0u);
  EXPECT_GT(reintegrated, 0u);
  EXPECT_GT(kept_old_pose, 0u);  // step 2 nudged poses below the thresholds

  // The last step moved every merged submap: the layer is the current set at current poses.
  const std::map<uint32_t, Pose4Dof>& current = pose_sets[steps.back().poses];
  for (const auto& [id, pose] : area.merged_poses()) {
    EXPECT_TRUE(pose.IsApprox(current.at(id), 0.0)) << "submap " << id;
  }
  LocalArea fresh(MazeLayer(), LocalAreaConfig{});
  const std::vector<voxel::BlockIndex> window = WindowBlocks(c, current, {7, 8});
  ASSERT_TRUE(fresh.Update(window, current, c.Lookup(), index).ok());
  ExpectSameLayer(area.layer(), fresh.layer());

  // Removing everything frees every block.
  const std::vector<voxel::BlockIndex> all_blocks = area.layer().SortedBlocks();
  const std::map<uint32_t, Pose4Dof> merged = area.merged_poses();
  const Result<LocalAreaUpdate> cleared = area.Update({}, current, c.Lookup(), index);
  ASSERT_TRUE(cleared.ok()) << cleared.reason();
  EXPECT_EQ(area.layer().num_blocks(), 0u);
  EXPECT_TRUE(area.merged_poses().empty());
  EXPECT_EQ(cleared->removed_blocks, all_blocks);
  EXPECT_TRUE(cleared->changed_blocks.empty());
  EXPECT_EQ(cleared->deintegrated.size(), merged.size());
}

TEST(LocalArea, MergesOnlySubmapsNearTheWindow) {
  Collection c;
  std::map<uint32_t, Pose4Dof> poses = PoseMap(test::TruePoses(c.submaps));
  // Id 100: submap 0's data 500 m away (another part of a long mission).
  c.copies.emplace(100, 0);
  poses.emplace(100, Nudged(poses.at(0), {500.0, 0.0, 0.0}, 0.0));
  voxel::SpatialIndex index(voxel::SpatialIndexConfig{});
  Reindex(index, c, poses);
  LocalArea area(MazeLayer(), LocalAreaConfig{});
  const std::vector<voxel::BlockIndex> window = WindowBlocks(c, poses, {0, 1});
  const Result<LocalAreaUpdate> update = area.Update(window, poses, c.Lookup(), index);
  ASSERT_TRUE(update.ok()) << update.reason();
  EXPECT_TRUE(area.merged_poses().contains(0));
  EXPECT_TRUE(area.merged_poses().contains(1));
  EXPECT_FALSE(area.merged_poses().contains(100));
  EXPECT_EQ(update->integrated.size(), area.merged_poses().size());
  const Eigen::Vector3d far_point = poses.at(100).position();
  EXPECT_FALSE(area.Observed(far_point));
  area.layer().ForEachBlock([&](const voxel::TsdfBlock& b) {
    EXPECT_LT(area.layer().grid().BlockOrigin(b.index()).x(), far_point.x() - 100.0);
  });
}

TEST(LocalArea, ReMergesOnlyBeyondTheThresholds) {
  const Collection c;
  std::map<uint32_t, Pose4Dof> poses = PoseMap(test::TruePoses(c.submaps));
  voxel::SpatialIndex index(voxel::SpatialIndexConfig{});
  Reindex(index, c, poses);
  LocalArea area(MazeLayer(), LocalAreaConfig{});
  const std::vector<voxel::BlockIndex> window = WindowBlocks(c, poses, {4});
  ASSERT_TRUE(area.Update(window, poses, c.Lookup(), index).ok());
  ASSERT_TRUE(area.merged_poses().contains(4));
  const Pose4Dof original = poses.at(4);
  const auto move_4 = [&](const Pose4Dof& to) {
    poses[4] = to;
    Result<LocalAreaUpdate> u = area.Update(window, poses, c.Lookup(), index);
    EXPECT_TRUE(u.ok()) << u.reason();
    EXPECT_TRUE(u->integrated.empty());
    EXPECT_TRUE(u->deintegrated.empty());
    return u->reintegrated;
  };
  const double deg = std::numbers::pi / 180;
  EXPECT_TRUE(move_4(Nudged(original, {0.15, 0.0, 0.0}, 0.0)).empty());
  EXPECT_TRUE(area.merged_poses().at(4).IsApprox(original, 0.0));
  EXPECT_TRUE(move_4(Nudged(original, {0.0, 0.0, 0.0}, 2.5 * deg)).empty());
  EXPECT_EQ(move_4(Nudged(original, {0.0, 0.0, 0.25}, 0.0)), std::vector<uint32_t>{4});
  EXPECT_TRUE(area.merged_poses().at(4).IsApprox(poses.at(4), 0.0));
  EXPECT_EQ(move_4(Nudged(poses.at(4), {0.0, 0.0, 0.0}, 3.5 * deg)), std::vector<uint32_t>{4});
}

TEST(LocalArea, FailuresNameTheSubmapAndChangeNothing) {
  Collection c;
  std::map<uint32_t, Pose4Dof> poses = PoseMap(test::TruePoses(c.submaps));
  voxel::SpatialIndex index(voxel::SpatialIndexConfig{});
  Reindex(index, c, poses);
  LocalArea area(MazeLayer(), LocalAreaConfig{});
  const std::vector<voxel::BlockIndex> window = WindowBlocks(c, poses, {2, 3});
  ASSERT_TRUE(area.Update(window, poses, c.Lookup(), index).ok());
  const voxel::TsdfLayer before = area.layer();
  const std::map<uint32_t, Pose4Dof> merged_before = area.merged_poses();

  // An indexed submap without a pose.
  c.copies.emplace(50, 3);
  index.Insert(50, poses.at(3), c.at(50).grid(), c.at(50).ObservedBlocks());
  Result<LocalAreaUpdate> u = area.Update(window, poses, c.Lookup(), index);
  ASSERT_FALSE(u.ok());
  EXPECT_NE(u.reason().find("submap 50"), std::string::npos) << u.reason();
  EXPECT_NE(u.reason().find("no pose"), std::string::npos) << u.reason();
  // ... and one without data.
  poses.emplace(50, poses.at(3));
  c.copies.erase(50);
  u = area.Update(window, poses, c.Lookup(), index);
  ASSERT_FALSE(u.ok());
  EXPECT_NE(u.reason().find("not in the collection"), std::string::npos) << u.reason();
  ExpectSameLayer(area.layer(), before);
  EXPECT_EQ(area.merged_poses().size(), merged_before.size());

  // A submap that must leave but was dropped from the collection cannot be removed.
  ASSERT_TRUE(index.Remove(50));
  const uint32_t first = merged_before.begin()->first;
  const SubmapLookup without_first = [&](uint32_t id) -> const ProcessedSubmap* {
    return id == first ? nullptr : c.Lookup()(id);
  };
  u = area.Update({}, poses, without_first, index);
  ASSERT_FALSE(u.ok());
  EXPECT_NE(u.reason().find("submap " + std::to_string(first)), std::string::npos) << u.reason();
  ExpectSameLayer(area.layer(), before);

  // Submaps of another resolution.
  voxel::LayerConfig fine = MazeLayer();
  fine.voxel_size_m = 0.1;
  LocalArea other(fine, LocalAreaConfig{});
  u = other.Update(window, poses, c.Lookup(), index);
  ASSERT_FALSE(u.ok());
  EXPECT_NE(u.reason().find("voxel size"), std::string::npos) << u.reason();
  EXPECT_EQ(other.layer().num_blocks(), 0u);

  LocalAreaConfig bad;
  bad.reintegrate_rotation_deg = -1.0;
  bad.window_margin_m = std::numeric_limits<double>::quiet_NaN();
  const ConfigErrors errors = ValidateConfig(bad, "local_area");
  ASSERT_EQ(errors.errors().size(), 2u);
  EXPECT_EQ(errors.errors()[0].path, "local_area.reintegrate_rotation_deg");
  EXPECT_EQ(errors.errors()[1].path, "local_area.window_margin_m");
}

TEST(SubmapQuery, AnswersLikeTheLocalAreaOnRandomPoints) {
  Collection c;
  std::map<uint32_t, Pose4Dof> poses =
      PoseMap(test::DriftedPoses(test::TruePoses(c.submaps), 0.3, 0.05, 0.05, /*seed=*/9));
  // A revisit: submap 5's data again, 0.4 m and 10 degrees off, under id 30.
  c.copies.emplace(30, 5);
  poses.emplace(30, Nudged(poses.at(5), {0.4, -0.2, 0.0}, 10 * std::numbers::pi / 180));
  voxel::SpatialIndex index(voxel::SpatialIndexConfig{});
  Reindex(index, c, poses);
  LocalArea area(MazeLayer(), LocalAreaConfig{});
  const std::vector<voxel::BlockIndex> window = WindowBlocks(c, poses, {5, 6});
  ASSERT_TRUE(area.Update(window, poses, c.Lookup(), index).ok());
  ASSERT_TRUE(area.merged_poses().contains(30));
  const SubmapQuery query(MazeLayer(), SubmapQueryConfig{}, index, poses, c.Lookup());
  const LocalMapView& merged_view = area;
  const LocalMapView& direct_view = query;

  Rng rng(5, "test/local_area/points");
  const voxel::Grid& g = area.layer().grid();
  size_t observed = 0, occupied = 0, free = 0, stacked = 0;
  constexpr int kPoints = 20000;
  for (int k = 0; k < kPoints; ++k) {
    const voxel::BlockIndex& b = window[rng.UniformIndex(window.size())];
    const Eigen::Vector3d p = g.BlockOrigin(b) + Eigen::Vector3d(rng.Uniform(0, g.block_size()),
                                                                 rng.Uniform(0, g.block_size()),
                                                                 rng.Uniform(0, g.block_size()));
    const voxel::TsdfVoxel* v = area.layer().FindVoxel(g.VoxelOf(p));
    const voxel::TsdfVoxel combined = query.CombinedVoxelAt(p);
    ASSERT_EQ(combined, v != nullptr ? *v : voxel::TsdfVoxel{}) << "point " << p.transpose();
    ASSERT_EQ(direct_view.StateAt(p), merged_view.StateAt(p));
    ASSERT_EQ(direct_view.Observed(p), merged_view.Observed(p));
    observed += combined.observed();
    occupied += merged_view.StateAt(p) == voxel::VoxelState::kOccupied;
    free += merged_view.StateAt(p) == voxel::VoxelState::kFree;
    // Several submaps merged at this voxel (the revisit overlaps its original).
    const ProcessedSubmap& s5 = c.at(5);
    stacked += combined.observed() &&
               s5.Observed(s5.grid().VoxelOf(OdomToSubmap(poses.at(30))(g.Center(g.VoxelOf(p))))) &&
               s5.Observed(s5.grid().VoxelOf(OdomToSubmap(poses.at(5))(g.Center(g.VoxelOf(p)))));
  }
  EXPECT_GT(observed, kPoints / 5);
  EXPECT_GT(occupied, 100u);
  EXPECT_GT(free, 1000u);
  EXPECT_GT(stacked, 100u);
}

}  // namespace
}  // namespace glocal::submaps
