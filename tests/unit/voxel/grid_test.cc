#include "glocal/voxel/grid.h"

#include <gtest/gtest.h>

#include "glocal/common/random.h"
#include "glocal/voxel/layer.h"
#include "glocal/voxel/voxels.h"

namespace glocal::voxel {
namespace {

TEST(GridTest, FloorDivRoundsTowardsNegativeInfinity) {
  EXPECT_EQ(FloorDiv(0, 16), 0);
  EXPECT_EQ(FloorDiv(15, 16), 0);
  EXPECT_EQ(FloorDiv(16, 16), 1);
  EXPECT_EQ(FloorDiv(-1, 16), -1);
  EXPECT_EQ(FloorDiv(-16, 16), -1);
  EXPECT_EQ(FloorDiv(-17, 16), -2);
}

TEST(GridTest, VoxelOfPointsOnBothSidesOfTheOrigin) {
  const Grid grid(LayerConfig{});
  EXPECT_EQ(grid.VoxelOf({0.0, 0.0, 0.0}), VoxelIndex(0, 0, 0));
  EXPECT_EQ(grid.VoxelOf({0.19, 0.2, 0.21}), VoxelIndex(0, 1, 1));
  EXPECT_EQ(grid.VoxelOf({-0.01, -0.2, -0.21}), VoxelIndex(-1, -1, -2));
  EXPECT_TRUE(grid.Center({-1, 0, 2}).isApprox(Eigen::Vector3d(-0.1, 0.1, 0.5)));
  EXPECT_EQ(grid.BlockOf({-1, 15, 16}), BlockIndex(-1, 0, 1));
  EXPECT_EQ(grid.LocalOf({-1, 15, 16}), Eigen::Vector3i(15, 15, 0));
}

TEST(GridTest, IndexRoundTrips) {
  for (int32_t vps : {2, 8, 16}) {
    LayerConfig config;
    config.voxels_per_side = vps;
    config.voxel_size_m = 0.25;
    const Grid grid(config);
    Rng rng(7, "grid_test");
    for (int i = 0; i < 2000; ++i) {
      const VoxelIndex v(static_cast<int32_t>(rng.UniformIndex(400)) - 200,
                         static_cast<int32_t>(rng.UniformIndex(400)) - 200,
                         static_cast<int32_t>(rng.UniformIndex(400)) - 200);
      EXPECT_EQ(grid.VoxelOf(grid.Center(v)), v);
      const BlockIndex b = grid.BlockOf(v);
      const Eigen::Vector3i local = grid.LocalOf(v);
      ASSERT_TRUE((local.array() >= 0).all() && (local.array() < vps).all()) << v.transpose();
      EXPECT_EQ(grid.GlobalOf(b, local), v);
      EXPECT_EQ(grid.Unlinear(grid.Linear(local)), local);
      EXPECT_EQ(grid.BlockOfPoint(grid.Center(v)), b);
      // The voxel's centre lies inside its block.
      const Eigen::Vector3d rel = grid.Center(v) - grid.BlockOrigin(b);
      EXPECT_TRUE((rel.array() > 0).all() && (rel.array() < grid.block_size()).all());
    }
  }
}

TEST(GridTest, LinearIndexIsTheWireLayout) {
  const Grid grid(LayerConfig{});
  EXPECT_EQ(grid.Linear({1, 0, 0}), 1);
  EXPECT_EQ(grid.Linear({0, 1, 0}), 16);
  EXPECT_EQ(grid.Linear({0, 0, 1}), 256);
  EXPECT_EQ(grid.Linear({15, 15, 15}), 4095);
}

TEST(GridTest, LayerConfigValidation) {
  LayerConfig config;
  config.voxels_per_side = 12;
  config.voxel_size_m = 0.0;
  const ConfigErrors errors = ValidateConfig(config, "layer");
  EXPECT_FALSE(errors.ok());
  const std::string text = errors.ToString();
  EXPECT_NE(text.find("layer.voxels_per_side"), std::string::npos) << text;
  EXPECT_NE(text.find("layer.voxel_size_m"), std::string::npos) << text;
}

TEST(LayerTest, AllocateFindRemoveAndSortedOrder) {
  TsdfLayer layer(LayerConfig{});
  EXPECT_EQ(layer.Find({0, 0, 0}), nullptr);
  layer.Allocate({1, 0, 0}).at(5).observations = 1;
  layer.Allocate({0, 0, 1});
  layer.Allocate({-1, 2, 0});
  layer.Allocate({0, -1, 0});
  EXPECT_EQ(layer.num_blocks(), 4u);
  EXPECT_EQ(layer.Find({1, 0, 0})->at(5).observations, 1);
  // Allocate keeps an existing block.
  EXPECT_EQ(layer.Allocate({1, 0, 0}).at(5).observations, 1);
  const std::vector<BlockIndex> sorted = layer.SortedBlocks();
  const std::vector<BlockIndex> expected = {{0, -1, 0}, {1, 0, 0}, {-1, 2, 0}, {0, 0, 1}};
  EXPECT_EQ(sorted, expected);
  const VoxelIndex v = layer.grid().GlobalOf({1, 0, 0}, layer.grid().Unlinear(5));
  ASSERT_NE(layer.FindVoxel(v), nullptr);
  EXPECT_EQ(layer.FindVoxel(v)->observations, 1);
  TsdfLayer copy = layer;
  EXPECT_TRUE(layer.Remove({1, 0, 0}));
  EXPECT_FALSE(layer.Remove({1, 0, 0}));
  EXPECT_EQ(layer.FindVoxel(v), nullptr);
  EXPECT_EQ(copy.FindVoxel(v)->observations, 1);  // a deep copy
  EXPECT_EQ(layer.num_blocks(), 3u);
}

TEST(TsdfVoxelTest, ReadsTheWeightedMeanOfItsObservations) {
  TsdfVoxel v;
  EXPECT_FALSE(v.observed());
  EXPECT_EQ(StateOf(v, 0.1f), VoxelState::kUnknown);
  v.weighted_distance = int64_t{3 * kWeightScale} * (kDistanceScale / 2) +
                        int64_t{kWeightScale} * (-kDistanceScale / 4);  // 3 x 0.5 m, 1 x -0.25 m
  v.weight = 4 * kWeightScale;
  v.observations = 4;
  EXPECT_FLOAT_EQ(v.distance_m(), (3 * 0.5f - 0.25f) / 4);
  EXPECT_FLOAT_EQ(v.weight_value(), 4.0f);
  EXPECT_EQ(StateOf(v, 0.1f), VoxelState::kFree);
  EXPECT_EQ(StateOf(v, 0.4f), VoxelState::kOccupied);
}

}  // namespace
}  // namespace glocal::voxel
