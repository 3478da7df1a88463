// The spatial index: conservative coverage of submaps at any 4-DoF pose, update and removal,
// point / box / overlap queries against a brute-force reading of the per-submap cells.

#include "glocal/voxel/spatial_index.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numbers>
#include <set>

#include "glocal/common/random.h"
#include "test_support.h"

namespace glocal::submaps {
namespace {

// O-frame centres of a submap's observed voxels at pose T_O_M.
std::vector<Eigen::Vector3d> ObservedCentresO(const ProcessedSubmap& s, const Pose4Dof& T_O_M) {
  std::vector<Eigen::Vector3d> out;
  const voxel::Grid& g = s.grid();
  for (const auto& [block, bits] : s.observed) {
    for (int32_t i = 0; i < g.voxels_per_block(); ++i) {
      if (bits.test(i)) out.push_back(T_O_M * g.Center(g.GlobalOf(block, g.Unlinear(i))));
    }
  }
  return out;
}

// The O-frame bounds of every corner of every observed block: no cell may lie wholly outside.
Eigen::AlignedBox3d ObservedBlocksBoxO(const ProcessedSubmap& s, const Pose4Dof& T_O_M) {
  Eigen::AlignedBox3d box;
  const double bs = s.grid().block_size();
  for (const auto& [block, bits] : s.observed) {
    for (int c = 0; c < 8; ++c) {
      box.extend(T_O_M * (s.grid().BlockOrigin(block) +
                          Eigen::Vector3d((c & 1) ? bs : 0, (c & 2) ? bs : 0, (c & 4) ? bs : 0)));
    }
  }
  return box;
}

Eigen::AlignedBox3d CellBox(const voxel::CellIndex& cell, double size) {
  const Eigen::Vector3d lo = cell.cast<double>() * size;
  return {lo, lo + Eigen::Vector3d::Constant(size)};
}

TEST(SpatialIndex, CoversEveryObservedVoxelAtRandomPoses) {
  const std::vector<ProcessedSubmap>& submaps = test::MazeSubmaps();
  ASSERT_GE(submaps.size(), 4u);
  voxel::SpatialIndex index(voxel::SpatialIndexConfig{});
  Rng rng(7, "test/spatial_index/poses");
  std::map<uint32_t, Pose4Dof> poses;
  size_t checked = 0;
  for (uint32_t id = 0; id < 12; ++id) {
    const ProcessedSubmap& s = submaps[id % 4];
    // Any yaw, including the 45 degree spans the original's CHECK refused.
    const Pose4Dof pose(
        Eigen::Vector3d(rng.Uniform(-40, 40), rng.Uniform(-40, 40), rng.Uniform(-5, 5)),
        id == 0 ? std::numbers::pi / 4 : rng.Uniform(-std::numbers::pi, std::numbers::pi));
    index.Insert(id, pose, s.grid(), s.ObservedBlocks());
    poses.emplace(id, pose);
    for (const Eigen::Vector3d& p : ObservedCentresO(s, pose)) {
      const std::vector<uint32_t> ids = index.SubmapsAt(p);
      ASSERT_TRUE(std::binary_search(ids.begin(), ids.end(), id)) << "submap " << id;
      ++checked;
    }
  }
  EXPECT_GT(checked, 100000u);
  // Conservative, not unbounded: every cell touches the submap's transformed observed blocks.
  for (const auto& [id, pose] : poses) {
    const Eigen::AlignedBox3d bounds = ObservedBlocksBoxO(submaps[id % 4], pose);
    ASSERT_FALSE(index.CellsOf(id).empty());
    for (const voxel::CellIndex& cell : index.CellsOf(id)) {
      EXPECT_FALSE(CellBox(cell, index.cell_size()).intersection(bounds).isEmpty())
          << "submap " << id << " cell " << cell.transpose();
    }
  }
}

TEST(SpatialIndex, UpdateMovesAndRemoveForgets) {
  const std::vector<ProcessedSubmap>& submaps = test::MazeSubmaps();
  voxel::SpatialIndex index(voxel::SpatialIndexConfig{});
  const Pose4Dof here = submaps[2].submap.T_O_M;
  const Pose4Dof there(here.position() + Eigen::Vector3d(200.0, -100.0, 3.0), 1.0);
  index.Insert(2, here, submaps[2].grid(), submaps[2].ObservedBlocks());
  index.Insert(5, submaps[5].submap.T_O_M, submaps[5].grid(), submaps[5].ObservedBlocks());
  const size_t cells_of_5 = index.CellsOf(5).size();
  const std::vector<Eigen::Vector3d> old_points = ObservedCentresO(submaps[2], here);
  const std::vector<Eigen::Vector3d> new_points = ObservedCentresO(submaps[2], there);
  ASSERT_FALSE(old_points.empty());

  index.Update(2, there, submaps[2].grid(), submaps[2].ObservedBlocks());
  EXPECT_EQ(index.num_submaps(), 2u);
  for (size_t k = 0; k < old_points.size(); k += 37) {
    const std::vector<uint32_t> at_old = index.SubmapsAt(old_points[k]);
    EXPECT_FALSE(std::binary_search(at_old.begin(), at_old.end(), 2u));
    const std::vector<uint32_t> at_new = index.SubmapsAt(new_points[k]);
    EXPECT_EQ(at_new, std::vector<uint32_t>{2});  // 200 m away from everything else
  }

  EXPECT_TRUE(index.Remove(2));
  EXPECT_FALSE(index.Contains(2));
  EXPECT_FALSE(index.Remove(2));
  EXPECT_EQ(index.num_cells(), cells_of_5);  // the removed submap left no cell behind
  for (size_t k = 0; k < new_points.size(); k += 37) {
    EXPECT_TRUE(index.SubmapsAt(new_points[k]).empty());
  }
  EXPECT_TRUE(index.Remove(5));
  EXPECT_EQ(index.num_cells(), 0u);
  EXPECT_EQ(index.num_submaps(), 0u);
}

TEST(SpatialIndex, BoxAndOverlapQueriesMatchBruteForce) {
  const std::vector<ProcessedSubmap>& submaps = test::MazeSubmaps();
  const std::vector<Pose4Dof> poses =
      test::DriftedPoses(test::TruePoses(submaps), 0.2, 0.05, 0.03, /*seed=*/3);
  voxel::SpatialIndex index(voxel::SpatialIndexConfig{});
  for (uint32_t id = 0; id < submaps.size(); ++id)
    index.Insert(id, poses[id], submaps[id].grid(), submaps[id].ObservedBlocks());

  const auto touches = [&](uint32_t id, const Eigen::AlignedBox3d& box) {
    for (const voxel::CellIndex& c : index.CellsOf(id)) {
      if (!CellBox(c, index.cell_size()).intersection(box).isEmpty()) return true;
    }
    return false;
  };
  Rng rng(11, "test/spatial_index/boxes");
  Eigen::AlignedBox3d region;
  for (uint32_t id = 0; id < submaps.size(); ++id) {
    region.extend(ObservedBlocksBoxO(submaps[id], poses[id]));
  }
  std::vector<Eigen::AlignedBox3d> boxes;
  std::set<uint32_t> union_ids;
  size_t non_empty = 0;
  for (int k = 0; k < 40; ++k) {
    const Eigen::Vector3d c(rng.Uniform(region.min().x(), region.max().x()),
                            rng.Uniform(region.min().y(), region.max().y()),
                            rng.Uniform(region.min().z(), region.max().z()));
    const Eigen::Vector3d half(rng.Uniform(0.1, 6.0), rng.Uniform(0.1, 6.0), rng.Uniform(0.1, 2));
    const Eigen::AlignedBox3d box(c - half, c + half);
    std::vector<uint32_t> expected;
    for (uint32_t id = 0; id < submaps.size(); ++id) {
      if (touches(id, box)) expected.push_back(id);
    }
    EXPECT_EQ(index.SubmapsInBox(box), expected) << "box " << k;
    non_empty += !expected.empty();
    boxes.push_back(box);
    union_ids.insert(expected.begin(), expected.end());
  }
  EXPECT_GT(non_empty, 10u);
  EXPECT_EQ(index.SubmapsInBoxes(boxes), std::vector<uint32_t>(union_ids.begin(), union_ids.end()));

  // A box far larger than the mapped region takes the occupied-cells path: every submap.
  const Eigen::AlignedBox3d huge(Eigen::Vector3d::Constant(-1e4), Eigen::Vector3d::Constant(1e4));
  EXPECT_EQ(index.SubmapsInBox(huge).size(), submaps.size());

  for (uint32_t id = 0; id < submaps.size(); ++id) {
    const std::vector<voxel::CellIndex>& mine = index.CellsOf(id);
    std::vector<uint32_t> expected;
    for (uint32_t other = 0; other < submaps.size(); ++other) {
      if (other == id) continue;
      const std::vector<voxel::CellIndex>& theirs = index.CellsOf(other);
      const bool share = std::any_of(mine.begin(), mine.end(), [&](const voxel::CellIndex& c) {
        return std::binary_search(theirs.begin(), theirs.end(), c, voxel::IndexLess);
      });
      if (share) expected.push_back(other);
    }
    EXPECT_EQ(index.OverlapCandidates(id), expected) << "submap " << id;
    // Consecutive submaps share scans (14 s windows cut every 6 s), so they must overlap.
    if (id > 0) {
      EXPECT_TRUE(std::binary_search(expected.begin(), expected.end(), id - 1));
    }
  }
}

TEST(SpatialIndex, SameInsertionsSameCellsInAnyOrder) {
  const std::vector<ProcessedSubmap>& submaps = test::MazeSubmaps();
  voxel::SpatialIndex forward(voxel::SpatialIndexConfig{}), backward(voxel::SpatialIndexConfig{});
  for (uint32_t id = 0; id < submaps.size(); ++id) {
    forward.Insert(id, submaps[id].submap.T_O_M, submaps[id].grid(), submaps[id].ObservedBlocks());
  }
  for (uint32_t id = static_cast<uint32_t>(submaps.size()); id-- > 0;) {
    backward.Insert(id, submaps[id].submap.T_O_M, submaps[id].grid(), submaps[id].ObservedBlocks());
  }
  ASSERT_EQ(forward.num_cells(), backward.num_cells());
  for (uint32_t id = 0; id < submaps.size(); ++id) {
    EXPECT_EQ(forward.CellsOf(id), backward.CellsOf(id));
    for (const voxel::CellIndex& c : forward.CellsOf(id)) {
      const Eigen::Vector3d centre = (c.cast<double>().array() + 0.5) * forward.cell_size();
      EXPECT_EQ(forward.SubmapsAt(centre), backward.SubmapsAt(centre));
    }
  }
}

TEST(SpatialIndex, ConfigValidationNamesTheField) {
  voxel::SpatialIndexConfig config;
  EXPECT_TRUE(ValidateConfig(config).ok());
  config.cell_size_m = 0.0;
  const ConfigErrors errors = ValidateConfig(config, "spatial_index");
  ASSERT_EQ(errors.errors().size(), 1u);
  EXPECT_EQ(errors.errors()[0].path, "spatial_index.cell_size_m");
  EXPECT_NE(errors.errors()[0].message.find("> 0"), std::string::npos);
}

}  // namespace
}  // namespace glocal::submaps
