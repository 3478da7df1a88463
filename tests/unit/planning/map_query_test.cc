#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "glocal/planning/layer_map_query.h"
#include "glocal/voxel/queries.h"

namespace glocal::planning {
namespace {

using Eigen::Vector3d;
using voxel::VoxelState;

// A window ESDF with the voxels of x in [0, 40) observed (y, z in [-10, 10)): free with their
// distance to an obstacle plane at x = 8 m (voxels from 40 on), the plane occupied; the
// conservative distance also counts the unknown space around the observed box.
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
        const int to_unknown = std::min({x + 1, y + 11, 10 - y, z + 11, 10 - z});
        e.conservative_distance_m = static_cast<float>(std::min(40 - x, to_unknown) * 0.2);
      }
    }
  }
  return esdf;
}

TEST(LayerMapQuery, CollisionChecksUseTheWindowAndTheClearingSphere) {
  const voxel::EsdfLayer window = Window();
  LayerMapQuery map(window);
  const double h = voxel::HalfDiagonal(map.grid());
  // Voxel 20 (centre x = 4.1 m) is 4.0 m from the plane and 2.0 m from the unknown space beyond
  // the observed box's y and z faces: a ball there must clear both.
  EXPECT_EQ(map.WindowDistance({4.1, 0.1, 0.1}), 4.0f);
  EXPECT_TRUE(map.SphereTraversable({4.1, 0.1, 0.1}, 2.0 - h));
  EXPECT_FALSE(map.SphereTraversable({4.1, 0.1, 0.1}, 2.0 - h + 0.01));
  EXPECT_TRUE(map.SegmentTraversableOptimistic({4.1, 0.1, 0.1}, {4.1, 0.1, 0.1}, 4.0 - h));
  EXPECT_FALSE(map.SegmentTraversableOptimistic({4.1, 0.1, 0.1}, {4.1, 0.1, 0.1}, 4.0 - h + 0.01));
  // Towards the plane: fine until the ball (plus the sampling margin) touches it.
  EXPECT_TRUE(map.SegmentTraversable({2.0, 0.0, 0.0}, {5.0, 0.0, 0.0}, 1.0));
  EXPECT_FALSE(map.SegmentTraversable({2.0, 0.0, 0.0}, {7.5, 0.0, 0.0}, 1.0));
  // Observed, but 0.6 m from the unknown space at x < 0: too close for a 0.5 m ball, unless it is
  // the blind zone around the robot.
  EXPECT_FALSE(map.SphereTraversable({0.5, 0.0, 0.0}, 0.5));
  // Unobserved (x < 0): only the optimistic check or the clearing sphere accept it.
  EXPECT_EQ(map.WindowDistance({-1.0, 0.0, 0.0}), std::nullopt);
  EXPECT_FALSE(map.SegmentTraversable({-1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, 0.5));
  EXPECT_TRUE(map.SegmentTraversableOptimistic({-1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, 0.5));
  map.SetClearingSphere({0.0, 0.0, 0.0}, 1.1);
  EXPECT_TRUE(map.SphereTraversable({0.5, 0.0, 0.0}, 0.5));
  EXPECT_TRUE(map.SegmentTraversable({-1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, 0.5));
  EXPECT_FALSE(map.SegmentTraversable({-2.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, 0.5));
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
