#include <gtest/gtest.h>

#include <cmath>

#include "glocal/planning/layer_map_query.h"
#include "glocal/voxel/queries.h"

namespace glocal::planning {
namespace {

using Eigen::Vector3d;
using voxel::VoxelState;

// A window ESDF with the voxels of x in [0, 40) observed (y, z in [-10, 10)): free with their
// distance to an obstacle plane at x = 8 m (voxels from 40 on), the plane occupied.
voxel::EsdfLayer Window() {
  voxel::EsdfLayer esdf{voxel::LayerConfig{}};
  const voxel::Grid& grid = esdf.grid();
  for (int z = -10; z < 10; ++z) {
    for (int y = -10; y < 10; ++y) {
      for (int x = 0; x <= 40; ++x) {
        const voxel::VoxelIndex v(x, y, z);
        voxel::EsdfBlock& block = esdf.Allocate(grid.BlockOf(v));
        voxel::EsdfVoxel& e = block.at(grid.Linear(grid.LocalOf(v)));
        e.state = x == 40 ? VoxelState::kOccupied : VoxelState::kFree;
        e.distance_m = static_cast<float>((40 - x) * 0.2);
      }
    }
  }
  return esdf;
}

TEST(LayerMapQuery, CollisionChecksUseTheWindowAndTheClearingSphere) {
  const voxel::EsdfLayer window = Window();
  LayerMapQuery map(window);
  const double h = voxel::HalfDiagonal(map.grid());
  // At x = 4.1 m the voxel centre is 3.8 m... (voxel 20: centre 4.1, distance 4.0 m).
  EXPECT_EQ(map.WindowDistance({4.1, 0.1, 0.1}), 4.0f);
  EXPECT_TRUE(map.SphereTraversable({4.1, 0.1, 0.1}, 4.0 - h));
  EXPECT_FALSE(map.SphereTraversable({4.1, 0.1, 0.1}, 4.0 - h + 0.01));
  // Towards the plane: fine until the ball (plus the sampling margin) touches it.
  EXPECT_TRUE(map.SegmentTraversable({1.0, 0.0, 0.0}, {5.0, 0.0, 0.0}, 1.0));
  EXPECT_FALSE(map.SegmentTraversable({1.0, 0.0, 0.0}, {7.5, 0.0, 0.0}, 1.0));
  // Unobserved (x < 0): only the optimistic check or the clearing sphere accept it.
  EXPECT_EQ(map.WindowDistance({-1.0, 0.0, 0.0}), std::nullopt);
  EXPECT_FALSE(map.SegmentTraversable({-1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, 0.5));
  EXPECT_TRUE(map.SegmentTraversableOptimistic({-1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, 0.5));
  map.SetClearingSphere({0.0, 0.0, 0.0}, 1.1);
  EXPECT_TRUE(map.SegmentTraversable({-1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, 0.5));
  EXPECT_FALSE(map.SegmentTraversable({-2.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, 0.5));
  // What the robot flies into must have been observed: the clearing sphere does not count.
  EXPECT_FALSE(map.SegmentObservedFree({-1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, 0.5));
  EXPECT_FALSE(map.SegmentObservedFree({-0.1, 0.0, 0.0}, {0.5, 0.0, 0.0}, 0.5));
  EXPECT_TRUE(map.SegmentObservedFree({0.1, 0.0, 0.0}, {5.0, 0.0, 0.0}, 1.0));
  EXPECT_FALSE(map.SegmentObservedFree({1.0, 0.0, 0.0}, {7.5, 0.0, 0.0}, 1.0));
  // The optimistic check still stops at what the window knows.
  EXPECT_FALSE(map.SegmentTraversableOptimistic({-5.0, 0.0, 0.0}, {7.5, 0.0, 0.0}, 1.0));
  // Non-finite input is never traversable.
  EXPECT_FALSE(map.SegmentTraversable({NAN, 0.0, 0.0}, {1.0, 0.0, 0.0}, 0.5));
}

TEST(LayerMapQuery, GainsLookAtTheWindowThenTheLocalArea) {
  const voxel::EsdfLayer window = Window();
  const LayerMapQuery without(window);
  EXPECT_EQ(without.GainState({5, 0, 0}), VoxelState::kFree);
  EXPECT_EQ(without.GainState({40, 0, 0}), VoxelState::kOccupied);
  EXPECT_EQ(without.GainState({-5, 0, 0}), VoxelState::kUnknown);
  // The local area saw x < 0 as free and everything else as occupied: the window wins where it
  // observed.
  const LayerMapQuery with(window, [](const voxel::VoxelIndex& v) {
    return v.x() < 0 ? VoxelState::kFree : VoxelState::kOccupied;
  });
  EXPECT_EQ(with.GainState({5, 0, 0}), VoxelState::kFree);
  EXPECT_EQ(with.GainState({-5, 0, 0}), VoxelState::kFree);
  EXPECT_EQ(with.GainState({5, 50, 0}), VoxelState::kOccupied);
}

}  // namespace
}  // namespace glocal::planning
