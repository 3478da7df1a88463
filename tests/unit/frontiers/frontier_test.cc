// Submap frontiers: candidates on hand-computable submaps (also one whose origin is unknown, the
// original's #32), the global set as submaps overlap, move and are seen by the window, and the
// two comparison methods agreeing with it.

#include <algorithm>
#include <functional>
#include <iostream>
#include <iterator>
#include <map>
#include <vector>

#include <gtest/gtest.h>

#include "glocal/common/random.h"
#include "glocal/frontiers/frontier_baselines.h"
#include "glocal/frontiers/frontier_tracker.h"
#include "glocal/frontiers/submap_frontiers.h"

namespace glocal::frontiers {
namespace {

using voxel::VoxelIndex;

enum class Cell { kUnknown, kFree, kOccupied };

// A submap whose voxels in [lo, hi] (M indices) are what `cell` says; the rest unknown.
voxel::Submap MakeSubmap(uint32_t id, const Pose4Dof& T_O_M, const VoxelIndex& lo,
                         const VoxelIndex& hi, const std::function<Cell(const VoxelIndex&)>& cell) {
  voxel::Submap s{.id = id,
                  .start = {},
                  .end = {},
                  .T_O_M = T_O_M,
                  .scan_stamps = {},
                  .T_O_S = {},
                  .tsdf = voxel::TsdfLayer(voxel::LayerConfig{})};
  const voxel::Grid& grid = s.tsdf.grid();
  for (int32_t z = lo.z(); z <= hi.z(); ++z) {
    for (int32_t y = lo.y(); y <= hi.y(); ++y) {
      for (int32_t x = lo.x(); x <= hi.x(); ++x) {
        const VoxelIndex v(x, y, z);
        const Cell c = cell(v);
        if (c == Cell::kUnknown) continue;
        voxel::TsdfBlock& block = s.tsdf.Allocate(grid.BlockOf(v));
        voxel::TsdfVoxel& voxel = block.at(grid.Linear(grid.LocalOf(v)));
        const double d = c == Cell::kFree ? 1.0 : 0.0;
        voxel.weight = voxel::kWeightScale;
        voxel.weighted_distance =
            static_cast<int64_t>(d * voxel::kDistanceScale) * voxel::kWeightScale;
        voxel.observations = 1;
        ++block.used;
      }
    }
  }
  return s;
}

// Free voxels filling [lo, hi], nothing else observed.
voxel::Submap FreeBox(uint32_t id, const Pose4Dof& T_O_M, const VoxelIndex& lo,
                      const VoxelIndex& hi) {
  return MakeSubmap(id, T_O_M, lo, hi, [](const VoxelIndex&) { return Cell::kFree; });
}

// The voxels of the one-voxel shell around [lo, hi].
std::vector<VoxelIndex> Shell(const VoxelIndex& lo, const VoxelIndex& hi) {
  std::vector<VoxelIndex> out;
  for (int32_t z = lo.z() - 1; z <= hi.z() + 1; ++z) {
    for (int32_t y = lo.y() - 1; y <= hi.y() + 1; ++y) {
      for (int32_t x = lo.x() - 1; x <= hi.x() + 1; ++x) {
        const VoxelIndex v(x, y, z);
        if ((v.array() >= lo.array()).all() && (v.array() <= hi.array()).all()) continue;
        out.push_back(v);
      }
    }
  }
  std::sort(out.begin(), out.end(), voxel::IndexLess);
  return out;
}

// The O voxels of a set's clusters, IndexLess order.
std::vector<VoxelIndex> Voxels(const FrontierSet& set) {
  const voxel::Grid grid{voxel::LayerConfig{}};
  std::vector<VoxelIndex> out;
  for (const FrontierCluster& c : set.clusters) {
    for (const Eigen::Vector3d& p : c.points_O) out.push_back(grid.VoxelOf(p));
  }
  std::sort(out.begin(), out.end(), voxel::IndexLess);
  return out;
}

Pose4Dof At(double x, double y, double z) { return Pose4Dof(Vector3(x, y, z), 0.0); }

class FakeView : public ObservedView {
 public:
  explicit FakeView(std::function<bool(const Eigen::Vector3d&)> f) : f_(std::move(f)) {}
  bool Observed(const Eigen::Vector3d& p_O) const override { return f_(p_O); }

 private:
  std::function<bool(const Eigen::Vector3d&)> f_;
};

TEST(Candidates, AreTheUnknownShellOfTheFreeSpace) {
  const VoxelIndex lo(0, 0, 0), hi(4, 4, 4);
  const voxel::Submap s = FreeBox(0, At(0, 0, 0), lo, hi);
  const std::vector<VoxelIndex> candidates = ComputeCandidates(s.tsdf, CandidateConfig{});
  EXPECT_EQ(candidates.size(), 7u * 7 * 7 - 5 * 5 * 5);
  EXPECT_EQ(candidates, Shell(lo, hi));
}

TEST(Candidates, OccupiedVoxelsAreNeitherCandidatesNorSeeds) {
  // A free 5^3 cube with an observed wall (occupied) covering its +x face and beyond.
  const voxel::Submap s =
      MakeSubmap(0, At(0, 0, 0), {0, -1, -1}, {5, 5, 5}, [](const VoxelIndex& v) {
        if (v.x() == 5) return Cell::kOccupied;
        return (v.array() >= 0).all() && (v.array() <= 4).all() ? Cell::kFree : Cell::kUnknown;
      });
  const std::vector<VoxelIndex> candidates = ComputeCandidates(s.tsdf, CandidateConfig{});
  std::vector<VoxelIndex> expected = Shell({0, 0, 0}, {4, 4, 4});
  std::erase_if(expected, [](const VoxelIndex& v) { return v.x() == 5; });
  EXPECT_EQ(candidates.size(), 7u * 7 * 7 - 5 * 5 * 5 - 7 * 7);
  EXPECT_EQ(candidates, expected);
}

// The original flood-filled from the submap origin; a submap whose origin neighbourhood is
// unknown then had no frontiers at all (ethz-asl/glocal_exploration#32).
TEST(Candidates, FoundWhenTheSubmapOriginIsUnknown) {
  const VoxelIndex lo(30, 12, 3), hi(34, 16, 7);
  const voxel::Submap s = FreeBox(0, At(0, 0, 0), lo, hi);
  ASSERT_EQ(s.tsdf.FindVoxel(VoxelIndex(0, 0, 0)), nullptr);
  EXPECT_EQ(ComputeCandidates(s.tsdf, CandidateConfig{}), Shell(lo, hi));
}

TEST(ObservedMask, MatchesTheLayer) {
  const voxel::Submap s =
      MakeSubmap(0, At(0, 0, 0), {-20, -3, 0}, {20, 3, 2}, [](const VoxelIndex& v) {
        return (v.x() + 2 * v.y() + 3 * v.z()) % 3 == 0 ? Cell::kFree : Cell::kUnknown;
      });
  const ObservedMask mask(s.tsdf);
  for (int32_t x = -22; x <= 22; ++x) {
    for (int32_t y = -4; y <= 4; ++y) {
      for (int32_t z = -1; z <= 3; ++z) {
        const voxel::TsdfVoxel* v = s.tsdf.FindVoxel({x, y, z});
        ASSERT_EQ(mask.Observed({x, y, z}), v != nullptr && v->observed())
            << x << " " << y << " " << z;
      }
    }
  }
  EXPECT_TRUE(mask.bounds().contains(Eigen::Vector3d(-4.0, -0.6, 0.0)));
  EXPECT_FALSE(mask.bounds().contains(Eigen::Vector3d(0.0, 0.0, -0.01)));
}

FrontierTrackerConfig SmallClusters() {
  FrontierTrackerConfig config;
  config.min_cluster_voxels = 20;
  return config;
}

// Two free boxes side by side in two submaps: each one's candidates on the shared face are the
// other's free space, so the global set is the shell of the union.
TEST(FrontierTracker, SubmapsThatObserveEachOthersCandidatesCancelThem) {
  FrontierTracker tracker(SmallClusters());
  const voxel::Submap a = FreeBox(0, At(0, 0, 0), {0, 0, 0}, {4, 4, 4});
  // Submap 1's frame sits one block up in x; its box covers O voxels x in [5, 9].
  const voxel::Submap b = FreeBox(1, At(3.2, 0, 0), {-11, 0, 0}, {-7, 4, 4});
  ASSERT_TRUE(tracker.AddSubmap(ComputeSubmapFrontiers(a, CandidateConfig{})).ok());
  ASSERT_TRUE(tracker.AddSubmap(ComputeSubmapFrontiers(b, CandidateConfig{})).ok());
  const FrontierSet set = tracker.Update(nullptr);
  ASSERT_EQ(set.clusters.size(), 1u);
  EXPECT_EQ(Voxels(set), Shell({0, 0, 0}, {9, 4, 4}));
  EXPECT_EQ(set.active, 12u * 7 * 7 - 10 * 5 * 5);
  EXPECT_EQ(set.clusters[0].owners, (std::vector<uint32_t>{0, 1}));
  EXPECT_FALSE(set.explored());
}

// Outside the exploration bounds nothing is a frontier: a ceiling at z = 0.5 m cuts the shell's
// top layers off (voxel centres at z > 0.5 m), and what is left is still one cluster.
TEST(FrontierTracker, CandidatesOutsideTheBoundsAreNoFrontier) {
  FrontierTrackerConfig config = SmallClusters();
  config.bounds_min_m = {-10.0, -10.0, -10.0};
  config.bounds_max_m = {10.0, 10.0, 0.5};
  FrontierTracker tracker(config);
  const voxel::Submap a = FreeBox(0, At(0, 0, 0), {0, 0, 0}, {4, 4, 4});
  ASSERT_TRUE(tracker.AddSubmap(ComputeSubmapFrontiers(a, CandidateConfig{})).ok());
  const FrontierSet set = tracker.Update(nullptr);
  const voxel::Grid grid{voxel::LayerConfig{}};
  std::vector<VoxelIndex> expected;
  for (const VoxelIndex& v : Shell({0, 0, 0}, {4, 4, 4})) {
    if (grid.Center(v).z() <= 0.5) expected.push_back(v);
  }
  ASSERT_LT(expected.size(), Shell({0, 0, 0}, {4, 4, 4}).size());
  ASSERT_EQ(set.clusters.size(), 1u);
  EXPECT_EQ(Voxels(set), expected);
  // Unbounded (the default), the whole shell.
  FrontierTracker unbounded(SmallClusters());
  ASSERT_TRUE(unbounded.AddSubmap(ComputeSubmapFrontiers(a, CandidateConfig{})).ok());
  EXPECT_EQ(Voxels(unbounded.Update(nullptr)), Shell({0, 0, 0}, {4, 4, 4}));
}

// Moving a submap moves exactly its own frontiers, and where it lands next to another submap
// they cancel as if it had been there from the start.
TEST(FrontierTracker, MovingASubmapChangesExactlyItsFrontiers) {
  FrontierTracker tracker(SmallClusters());
  const voxel::Submap a = FreeBox(0, At(0, 0, 0), {0, 0, 0}, {4, 4, 4});
  const voxel::Submap b = FreeBox(1, At(3.2, 0, 0), {-11, 0, 0}, {-7, 4, 4});
  ASSERT_TRUE(tracker.AddSubmap(ComputeSubmapFrontiers(a, CandidateConfig{})).ok());
  ASSERT_TRUE(tracker.AddSubmap(ComputeSubmapFrontiers(b, CandidateConfig{})).ok());
  // Far apart first: two separate shells.
  tracker.SetPoses({{1, At(23.2, 0, 0)}});
  FrontierSet set = tracker.Update(nullptr);
  EXPECT_EQ(set.replaced, 1u);
  ASSERT_EQ(set.clusters.size(), 2u);
  std::vector<VoxelIndex> expected = Shell({0, 0, 0}, {4, 4, 4});
  const std::vector<VoxelIndex> far = Shell({105, 0, 0}, {109, 4, 4});
  expected.insert(expected.end(), far.begin(), far.end());
  std::sort(expected.begin(), expected.end(), voxel::IndexLess);
  EXPECT_EQ(Voxels(set), expected);
  // A move below the thresholds changes nothing.
  tracker.SetPoses({{1, At(23.25, 0, 0)}});
  set = tracker.Update(nullptr);
  EXPECT_EQ(set.replaced, 0u);
  EXPECT_EQ(set.rechecked, 0u);
  EXPECT_EQ(Voxels(set), expected);
  // Back next to submap 0: the shared face cancels.
  tracker.SetPoses({{1, At(3.2, 0, 0)}});
  set = tracker.Update(nullptr);
  EXPECT_EQ(set.replaced, 1u);
  EXPECT_EQ(Voxels(set), Shell({0, 0, 0}, {9, 4, 4}));
  EXPECT_EQ(tracker.placed_poses().at(1).position().x(), 3.2);
}

TEST(FrontierTracker, TheWindowsOwnCandidatesJoinWhereNoSubmapObservesThem) {
  FrontierTracker tracker(SmallClusters());
  // The submap saw the free box [0, 4]^3; the window has seen it and the box [5, 9] x [0, 4]^2
  // beyond it (free), so the submap's shell is observed on its +x side and the true frontier is
  // the window's shell around [0, 9] x [0, 4]^2.
  ASSERT_TRUE(tracker
                  .AddSubmap(ComputeSubmapFrontiers(FreeBox(0, At(0, 0, 0), {0, 0, 0}, {4, 4, 4}),
                                                    CandidateConfig{}))
                  .ok());
  const voxel::Submap window_map = FreeBox(99, At(0, 0, 0), {0, 0, 0}, {9, 4, 4});
  const std::vector<VoxelIndex> window_candidates =
      ComputeCandidates(window_map.tsdf, CandidateConfig{});
  const voxel::Grid grid(voxel::LayerConfig{});
  const FakeView window([&](const Eigen::Vector3d& p) {
    const voxel::TsdfVoxel* v = window_map.tsdf.FindVoxel(grid.VoxelOf(p));
    return v != nullptr && v->observed();
  });
  // Alone, the submap's candidates the window did not observe.
  const FrontierSet without = tracker.Update(&window);
  const FrontierSet set = tracker.Update(&window, window_candidates);
  EXPECT_EQ(Voxels(set), Shell({0, 0, 0}, {9, 4, 4}));
  EXPECT_EQ(set.active, Shell({0, 0, 0}, {9, 4, 4}).size());
  // The window's candidates the submap holds already are not counted twice.
  EXPECT_EQ(set.window_candidates, Shell({0, 0, 0}, {9, 4, 4}).size() - without.active);
  EXPECT_FALSE(set.explored());
  // Where a submap observes a window candidate it is none: a second submap that saw a wall at
  // x = 10 (occupied voxels, observed) removes the window's +x face.
  const auto in_set = [](const FrontierSet& f, const VoxelIndex& v) {
    const std::vector<VoxelIndex> voxels = Voxels(f);
    return std::binary_search(voxels.begin(), voxels.end(), v, voxel::IndexLess);
  };
  ASSERT_TRUE(in_set(set, VoxelIndex(10, 2, 2)));
  ASSERT_TRUE(tracker
                  .AddSubmap(ComputeSubmapFrontiers(
                      MakeSubmap(1, At(0, 0, 0), {10, -1, -1}, {10, 5, 5},
                                 [](const VoxelIndex&) { return Cell::kOccupied; }),
                      CandidateConfig{}))
                  .ok());
  const FrontierSet walled = tracker.Update(&window, window_candidates);
  for (int32_t z = -1; z <= 5; ++z) {
    for (int32_t y = -1; y <= 5; ++y) EXPECT_FALSE(in_set(walled, VoxelIndex(10, y, z)));
  }
  EXPECT_TRUE(in_set(walled, VoxelIndex(-1, 2, 2)));
}

TEST(FrontierTracker, PosesThatArriveBeforeTheirSubmapAreUsed) {
  FrontierTracker tracker(SmallClusters());
  tracker.SetPoses({{0, At(2.0, 0, 0)}});
  ASSERT_TRUE(tracker
                  .AddSubmap(ComputeSubmapFrontiers(FreeBox(0, At(0, 0, 0), {0, 0, 0}, {4, 4, 4}),
                                                    CandidateConfig{}))
                  .ok());
  EXPECT_EQ(Voxels(tracker.Update(nullptr)), Shell({10, 0, 0}, {14, 4, 4}));
}

TEST(FrontierTracker, WhatTheWindowObservedIsNoFrontier) {
  FrontierTracker tracker(SmallClusters());
  ASSERT_TRUE(tracker
                  .AddSubmap(ComputeSubmapFrontiers(FreeBox(0, At(0, 0, 0), {0, 0, 0}, {4, 4, 4}),
                                                    CandidateConfig{}))
                  .ok());
  // The window has seen everything below z = 0.
  const FakeView window([](const Eigen::Vector3d& p) { return p.z() < 0.0; });
  const FrontierSet set = tracker.Update(&window);
  std::vector<VoxelIndex> expected = Shell({0, 0, 0}, {4, 4, 4});
  std::erase_if(expected, [](const VoxelIndex& v) { return v.z() < 0; });
  EXPECT_EQ(Voxels(set), expected);
  EXPECT_EQ(set.candidates, 7u * 7 * 7 - 5 * 5 * 5);
  // Without the window's observations they are back (the submaps' own check is cached).
  EXPECT_EQ(Voxels(tracker.Update(nullptr)), Shell({0, 0, 0}, {4, 4, 4}));
}

TEST(FrontierTracker, SmallClustersAreDroppedAndAnEmptySetMeansExplored) {
  FrontierTracker tracker(FrontierTrackerConfig{});  // 100 voxels, the maze's
  ASSERT_TRUE(tracker
                  .AddSubmap(ComputeSubmapFrontiers(FreeBox(0, At(0, 0, 0), {0, 0, 0}, {0, 0, 0}),
                                                    CandidateConfig{}))
                  .ok());
  const FrontierSet set = tracker.Update(nullptr);
  EXPECT_EQ(set.active, 26u);
  EXPECT_EQ(set.small_clusters, 1u);
  EXPECT_TRUE(set.explored());
}

TEST(FrontierTracker, SubmapsWithoutCandidatesAreNotExplored) {
  FrontierTracker tracker(FrontierTrackerConfig{});
  // Nothing observed as free (a box of occupied voxels): no candidate, so nothing is known of
  // the world.
  const voxel::Submap solid = MakeSubmap(3, At(0, 0, 0), {0, 0, 0}, {4, 4, 4},
                                         [](const VoxelIndex&) { return Cell::kOccupied; });
  ASSERT_TRUE(tracker.AddSubmap(ComputeSubmapFrontiers(solid, CandidateConfig{})).ok());
  const FrontierSet set = tracker.Update(nullptr);
  EXPECT_EQ(set.candidates, 0u);
  EXPECT_TRUE(set.clusters.empty());
  EXPECT_FALSE(set.explored());
}

TEST(FrontierTracker, SameSubmapsInAnyOrderGiveTheSameSet) {
  std::vector<voxel::Submap> submaps;
  for (uint32_t i = 0; i < 6; ++i) {
    submaps.push_back(FreeBox(i, At(3.2 * i, 0.2 * (i % 2), 0), {-3, -2, 0},
                              {3 + static_cast<int32_t>(i), 3, 4}));
  }
  FrontierTracker forward(SmallClusters()), backward(SmallClusters());
  for (size_t i = 0; i < submaps.size(); ++i) {
    ASSERT_TRUE(forward.AddSubmap(ComputeSubmapFrontiers(submaps[i], CandidateConfig{})).ok());
    ASSERT_TRUE(
        backward
            .AddSubmap(ComputeSubmapFrontiers(submaps[submaps.size() - 1 - i], CandidateConfig{}))
            .ok());
  }
  const FrontierSet a = forward.Update(nullptr), b = backward.Update(nullptr);
  ASSERT_EQ(a.clusters.size(), b.clusters.size());
  for (size_t i = 0; i < a.clusters.size(); ++i) {
    EXPECT_EQ(a.clusters[i].points_O, b.clusters[i].points_O);
    EXPECT_EQ(a.clusters[i].owners, b.clusters[i].owners);
  }
}

// Placing, moving and re-placing submaps keeps every candidate's observer count exact: after
// each round of random moves the set equals that of a tracker built from scratch at the poses.
TEST(FrontierTracker, IncrementalUpdatesEqualAFreshTracker) {
  Rng rng(5, "frontiers/test/incremental");
  std::vector<voxel::Submap> submaps;
  for (uint32_t i = 0; i < 8; ++i) {
    const int32_t seed = static_cast<int32_t>(i);
    submaps.push_back(MakeSubmap(i, At(1.6 * i, 0.4 * (i % 3), 0), {-6, -5, 0}, {6, 5, 4},
                                 [seed](const VoxelIndex& v) {
                                   if ((v.x() * 7 + v.y() * 3 + seed) % 11 == 0) {
                                     return Cell::kUnknown;
                                   }
                                   return v.z() == 0 ? Cell::kOccupied : Cell::kFree;
                                 }));
  }
  FrontierTracker tracker(SmallClusters());
  for (const voxel::Submap& s : submaps) {
    ASSERT_TRUE(tracker.AddSubmap(ComputeSubmapFrontiers(s, CandidateConfig{})).ok());
  }
  tracker.Update(nullptr);
  uint64_t replaced = 0;
  for (int round = 0; round < 6; ++round) {
    std::map<uint32_t, Pose4Dof> poses;
    for (const voxel::Submap& s : submaps) {
      if (!rng.Bernoulli(0.5)) continue;
      poses.emplace(s.id, s.T_O_M * Pose4Dof(Vector3(rng.Normal(0, 0.5), rng.Normal(0, 0.5), 0),
                                             rng.Normal(0, 0.1)));
    }
    tracker.SetPoses(poses);
    const FrontierSet set = tracker.Update(nullptr);
    FrontierTracker fresh(SmallClusters());
    fresh.SetPoses(tracker.placed_poses());
    for (const voxel::Submap& s : submaps) {
      ASSERT_TRUE(fresh.AddSubmap(ComputeSubmapFrontiers(s, CandidateConfig{})).ok());
    }
    const FrontierSet expected = fresh.Update(nullptr);
    EXPECT_EQ(set.candidates, expected.candidates) << "round " << round;
    EXPECT_EQ(set.active, expected.active) << "round " << round;
    EXPECT_EQ(Voxels(set), Voxels(expected)) << "round " << round;
    EXPECT_EQ(set.clusters.size(), expected.clusters.size()) << "round " << round;
    EXPECT_GT(expected.active, 0u);
    replaced += set.replaced;
  }
  EXPECT_GT(replaced, 10u);
}

TEST(FrontierTracker, RefusesASubmapTwiceAndAnotherGrid) {
  FrontierTracker tracker(SmallClusters());
  const voxel::Submap s = FreeBox(3, At(0, 0, 0), {0, 0, 0}, {2, 2, 2});
  ASSERT_TRUE(tracker.AddSubmap(ComputeSubmapFrontiers(s, CandidateConfig{})).ok());
  EXPECT_NE(tracker.AddSubmap(ComputeSubmapFrontiers(s, CandidateConfig{}))
                .reason()
                .find("submap 3 was added before"),
            std::string::npos);
  voxel::Submap coarse = FreeBox(4, At(0, 0, 0), {0, 0, 0}, {0, 0, 0});
  coarse.tsdf = voxel::TsdfLayer(voxel::LayerConfig{.voxel_size_m = 0.4});
  EXPECT_NE(tracker.AddSubmap(ComputeSubmapFrontiers(coarse, CandidateConfig{}))
                .reason()
                .find("another voxel grid"),
            std::string::npos);
}

TEST(FrontierTrackerConfig, ValidationNamesTheField) {
  FrontierTrackerConfig config;
  config.min_cluster_voxels = 0;
  config.reposition_yaw_deg = -1.0;
  const ConfigErrors errors = ValidateConfig(config, "frontiers");
  EXPECT_NE(errors.ToString().find("frontiers.min_cluster_voxels"), std::string::npos);
  EXPECT_NE(errors.ToString().find("frontiers.reposition_yaw_deg"), std::string::npos);
  FrontierTrackerConfig one_corner;
  one_corner.bounds_min_m = {0.0, 0.0, 0.0};
  EXPECT_NE(ValidateConfig(one_corner, "frontiers").ToString().find("frontiers.bounds_max_m"),
            std::string::npos);
  FrontierTrackerConfig inverted;
  inverted.bounds_min_m = {0.0, 0.0, 1.0};
  inverted.bounds_max_m = {1.0, 1.0, 0.0};
  const ConfigErrors inverted_errors = ValidateConfig(inverted, "frontiers");
  ASSERT_EQ(inverted_errors.errors().size(), 1u) << inverted_errors.ToString();
  EXPECT_EQ(inverted_errors.errors()[0].path, "frontiers.bounds_max_m");
}

// The comparison methods answer the same question: on overlapping, moved submaps and with a
// window view, Merged and Submap give Ours' frontier voxels.
TEST(FrontierBaselines, AgreeWithTheTracker) {
  std::vector<voxel::Submap> submaps;
  submaps.push_back(FreeBox(0, At(0, 0, 0), {0, 0, 0}, {4, 4, 4}));
  submaps.push_back(FreeBox(1, At(3.2, 0, 0), {-11, 0, 0}, {-7, 4, 4}));
  submaps.push_back(MakeSubmap(2, At(0, 3.2, 0), {-2, -2, -1}, {12, 8, 5}, [](const VoxelIndex& v) {
    if (v.z() == -1) return Cell::kOccupied;  // a floor
    return (v.x() + v.y()) % 7 == 0 ? Cell::kUnknown : Cell::kFree;
  }));
  FrontierTracker tracker(SmallClusters());
  std::map<uint32_t, const voxel::Submap*> by_id;
  for (const voxel::Submap& s : submaps) {
    ASSERT_TRUE(tracker.AddSubmap(ComputeSubmapFrontiers(s, CandidateConfig{})).ok());
    by_id[s.id] = &s;
  }
  tracker.SetPoses({{2, At(-1.0, 2.6, 0.4)}});
  const FakeView window([](const Eigen::Vector3d& p) { return p.x() > 2.5 && p.y() < 0.5; });
  const FrontierSet ours = tracker.Update(&window);
  const std::map<uint32_t, Pose4Dof> poses = tracker.placed_poses();
  const FrontierSet merged = MergedFrontiers(by_id, poses, SmallClusters(), &window);
  const FrontierSet direct =
      SubmapFrontierSearch(by_id, poses, tracker.spatial_index(), SmallClusters(), &window);
  ASSERT_FALSE(ours.clusters.empty());
  EXPECT_EQ(Voxels(merged), Voxels(ours));
  EXPECT_EQ(Voxels(direct), Voxels(ours));
  EXPECT_EQ(merged.clusters.size(), ours.clusters.size());
  EXPECT_EQ(direct.clusters.size(), ours.clusters.size());
}

// Under a rotation the methods quantize differently (Ours moves each candidate's centre into O,
// the others look each O voxel's centre up in the submap): they agree up to a few voxels.
TEST(FrontierBaselines, AgreeUpToQuantizationUnderRotation) {
  std::vector<voxel::Submap> submaps;
  submaps.push_back(FreeBox(0, At(0, 0, 0), {0, 0, 0}, {14, 9, 4}));
  submaps.push_back(FreeBox(1, Pose4Dof(Vector3(6.0, 1.0, 0.0), 0.3), {-8, -4, 0}, {8, 4, 4}));
  FrontierTracker tracker(SmallClusters());
  std::map<uint32_t, const voxel::Submap*> by_id;
  for (const voxel::Submap& s : submaps) {
    ASSERT_TRUE(tracker.AddSubmap(ComputeSubmapFrontiers(s, CandidateConfig{})).ok());
    by_id[s.id] = &s;
  }
  const FrontierSet ours = tracker.Update(nullptr);
  const std::map<uint32_t, Pose4Dof> poses = tracker.placed_poses();
  const std::vector<VoxelIndex> a = Voxels(ours);
  for (const FrontierSet& other :
       {MergedFrontiers(by_id, poses, SmallClusters(), nullptr),
        SubmapFrontierSearch(by_id, poses, tracker.spatial_index(), SmallClusters(), nullptr)}) {
    const std::vector<VoxelIndex> b = Voxels(other);
    std::vector<VoxelIndex> only;
    std::set_symmetric_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(only),
                                  voxel::IndexLess);
    std::cout << "ours " << a.size() << " voxels, other " << b.size() << ", differing "
              << only.size() << "\n";
    EXPECT_LT(static_cast<double>(only.size()), 0.1 * static_cast<double>(a.size()));
    EXPECT_EQ(other.clusters.size(), ours.clusters.size());
  }
}

}  // namespace
}  // namespace glocal::frontiers
