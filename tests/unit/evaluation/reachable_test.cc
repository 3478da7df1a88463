#include "glocal/evaluation/reachable.h"

#include <cmath>

#include <gtest/gtest.h>

#include "glocal/common/random.h"
#include "test_support.h"

namespace glocal::evaluation {
namespace {

using test::BoxSurface;
using test::TwoRooms;

Eigen::AlignedBox3d Box(const Vector3& lo, const Vector3& hi) { return {lo, hi}; }

TEST(TriangleBoxOverlap, SeparatingAxes) {
  const Vector3 c(0, 0, 0);
  const Vector3 h(1, 1, 1);
  // Through the cube.
  EXPECT_TRUE(TriangleBoxOverlap(c, h, {-3, -3, 0}, {3, -3, 0}, {0, 3, 0}));
  // Entirely inside.
  EXPECT_TRUE(TriangleBoxOverlap(c, h, {0.1, 0.1, 0.1}, {0.2, 0.1, 0.1}, {0.1, 0.2, 0.1}));
  // Beyond a face (box-normal axis).
  EXPECT_FALSE(TriangleBoxOverlap(c, h, {-3, -3, 1.5}, {3, -3, 1.5}, {0, 3, 1.5}));
  // Touching a face counts: the cube is closed.
  EXPECT_TRUE(TriangleBoxOverlap(c, h, {-3, -3, 1.0}, {3, -3, 1.0}, {0, 3, 1.0}));
  // The plane misses the cube although the bounding boxes overlap (plane axis).
  EXPECT_FALSE(TriangleBoxOverlap(c, h, {1.5, 1.5, -3}, {1.5, 1.5, 3}, {3, -0.5, 0}));
  // In the plane z = 0, beyond the line x + y = 2.3 (edge-cross axis only).
  EXPECT_FALSE(TriangleBoxOverlap(c, h, {1.5, 0.8, 0}, {0.8, 1.5, 0}, {1.5, 1.5, 0}));
  // ... and the same shape cutting the corner (x + y = 1.7).
  EXPECT_TRUE(TriangleBoxOverlap(c, h, {1.2, 0.5, 0}, {0.5, 1.2, 0}, {1.2, 1.2, 0}));
  // A degenerate triangle (a segment) through the cube and one beside it.
  EXPECT_TRUE(TriangleBoxOverlap(c, h, {-2, 0, 0}, {2, 0, 0}, {0, 0, 0}));
  EXPECT_FALSE(TriangleBoxOverlap(c, h, {-2, 2.5, 0}, {2, 2.5, 0}, {0, 2.5, 0}));
}

TEST(ReachableSpace, ClosedRoomWithWallsThroughVoxelCentres) {
  // Walls at 0.125 + 0.25 k pass through voxel centres: each occupies one voxel layer.
  // Room [0.125, 4.125]^2 x [0.125, 2.125] in the box [-1, 5]^2 x [-1, 3], 0.25 m voxels:
  // walls at x indices 4 and 20, inside 5..19 (15); z walls at 4 and 12, inside 5..11 (7).
  const Eigen::AlignedBox3d box = Box({-1, -1, -1}, {5, 5, 3});
  const auto mesh = BoxSurface({0.125, 0.125, 0.125}, {4.125, 4.125, 2.125});
  const auto space = ReachableSpace::Build(mesh, box, 0.25, {2.0, 2.0, 1.0});
  ASSERT_TRUE(space.ok()) << space.reason();
  EXPECT_EQ(space->index().dims(), Eigen::Vector3i(24, 24, 16));
  EXPECT_EQ(space->reachable_voxels(), 15u * 15u * 7u);
  EXPECT_EQ(space->occupied_voxels(), 17u * 17u * 9u - 15u * 15u * 7u);  // the shell
  EXPECT_DOUBLE_EQ(space->reachable_volume_m3(), 1575 * 0.25 * 0.25 * 0.25);
  for (uint64_t i = 0; i < space->index().size(); ++i) {
    const Eigen::Vector3i v = space->index().FromLinear(i);
    const bool inside =
        v.x() >= 5 && v.x() <= 19 && v.y() >= 5 && v.y() <= 19 && v.z() >= 5 && v.z() <= 11;
    EXPECT_EQ(space->Reachable(i), inside);
  }
  // From outside the room: the whole box but the shell and the room's inside.
  const auto outside = ReachableSpace::Build(mesh, box, 0.25, {-0.5, -0.5, -0.5});
  ASSERT_TRUE(outside.ok()) << outside.reason();
  EXPECT_EQ(outside->reachable_voxels(), 24u * 24u * 16u - 17u * 17u * 9u);
}

TEST(ReachableSpace, WallsOnVoxelFacesOccupyBothSides) {
  // Walls at whole multiples of 0.25 lie on voxel faces; both voxels touching them are
  // occupied. Room [0, 4]^2 x [0, 2]: x inside 4..19 minus walls 3, 4, 19, 20 -> 5..18 (14);
  // z inside 4..11 minus 3, 4, 11, 12 -> 5..10 (6).
  const auto space = ReachableSpace::Build(BoxSurface({0, 0, 0}, {4, 4, 2}),
                                           Box({-1, -1, -1}, {5, 5, 3}), 0.25, {2.1, 2.1, 1.1});
  ASSERT_TRUE(space.ok()) << space.reason();
  EXPECT_EQ(space->reachable_voxels(), 14u * 14u * 6u);
}

TEST(ReachableSpace, ZeroThicknessWallDoesNotLeakAndADoorDoes) {
  // Two rooms of 4 x 4 x 2 m side by side, walls through voxel centres (see above): each room
  // has 15 x 15 x 7 inside voxels. The door in the middle wall (x index 20) spans
  // y in [1.125, 2.125] and z in [0.125, 1.625]: its frame passes through the centres of
  // y indices 8 and 12 and z index 10, leaving 3 x 5 open voxels in the wall layer.
  const Eigen::AlignedBox3d box = Box({-1, -1, -1}, {9, 5, 3});
  const Vector3 origin(0.125, 0.125, 0.125);
  const Vector3 left(2.0, 2.0, 1.0);
  const Vector3 right(6.0, 2.0, 1.0);
  const auto closed = TwoRooms(origin, 4.0, 2.0, /*door=*/false);
  const auto with_door = TwoRooms(origin, 4.0, 2.0, /*door=*/true, 1.125, 2.125, 1.625);
  const auto closed_left = ReachableSpace::Build(closed, box, 0.25, left);
  const auto closed_right = ReachableSpace::Build(closed, box, 0.25, right);
  const auto open_left = ReachableSpace::Build(with_door, box, 0.25, left);
  ASSERT_TRUE(closed_left.ok() && closed_right.ok() && open_left.ok());
  EXPECT_EQ(closed_left->reachable_voxels(), 1575u);
  EXPECT_EQ(closed_right->reachable_voxels(), 1575u);
  EXPECT_EQ(open_left->reachable_voxels(), 2u * 1575u + 15u);
  const auto right_voxel = closed_left->index().Linear(closed_left->index().IndexOf(right));
  ASSERT_TRUE(right_voxel.has_value());
  EXPECT_FALSE(closed_left->Reachable(*right_voxel));
  EXPECT_TRUE(open_left->Reachable(*right_voxel));
}

TEST(ReachableSpace, SlantedZeroThicknessWallsNeverLeak) {
  // A closed box split by one large quad at a random slant: no voxel whose centre lies on the
  // far side of the plane may be reachable. Half the planes are nearly parallel to a voxel
  // face and pass through one, where a voxelization that is not conservative leaks first.
  Rng rng(11, "slanted_walls");
  const Eigen::AlignedBox3d box = Box({-2, -2, -1}, {2, 2, 1});
  for (int trial = 0; trial < 24; ++trial) {
    Vector3 n;
    Vector3 p0;
    if (trial % 2 == 0) {
      n = Vector3(rng.Normal(0, 1), rng.Normal(0, 1), rng.Normal(0, 1)).normalized();
      p0 = Vector3(rng.Uniform(-0.3, 0.3), rng.Uniform(-0.3, 0.3), rng.Uniform(-0.2, 0.2));
    } else {
      const int axis = (trial / 2) % 3;
      n = Vector3(rng.Uniform(-0.03, 0.03), rng.Uniform(-0.03, 0.03), rng.Uniform(-0.03, 0.03));
      n[axis] = 1.0;
      n.normalize();
      p0 = Vector3::Zero();  // 0 is a voxel face on every axis of this grid
    }
    const Vector3 u = n.unitOrthogonal();
    const Vector3 w = n.cross(u);
    world::TriangleMesh mesh;
    test::AddQuad(mesh, p0 + 10 * (u + w), p0 + 10 * (-u + w), p0 + 10 * (-u - w),
                  p0 + 10 * (u - w));
    // A start well inside the positive side.
    Vector3 start = p0 + 0.6 * n;
    if (!box.contains(start)) start = p0 - 0.6 * n;
    const double side = (start - p0).dot(n) > 0 ? 1.0 : -1.0;
    const auto space = ReachableSpace::Build(mesh, box, 0.2, start);
    ASSERT_TRUE(space.ok()) << space.reason();
    EXPECT_GT(space->reachable_voxels(), 100u);
    uint64_t wrong_side = 0;
    for (uint64_t i = 0; i < space->index().size(); ++i) {
      if (!space->Reachable(i)) continue;
      const Vector3 c = space->index().Center(space->index().FromLinear(i));
      if (side * (c - p0).dot(n) <= 0.0) ++wrong_side;
    }
    EXPECT_EQ(wrong_side, 0u) << "trial " << trial;
  }
}

TEST(ReachableSpace, VoxelizesALargeSlantedTriangleByItsArea) {
  // A 40 x 40 m tilted plane in a 40 x 40 x 10 m box: every column holds the few voxels the
  // plane crosses, and no voxel is marked twice.
  const Eigen::AlignedBox3d box = Box({-20, -20, -5}, {20, 20, 5});
  const GridIndex index(box, 0.2);
  world::TriangleMesh mesh;
  auto z = [](double x, double y) { return 0.1 * x + 0.05 * y; };
  test::AddQuad(mesh, {-20, -20, z(-20, -20)}, {20, -20, z(20, -20)}, {20, 20, z(20, 20)},
                {-20, 20, z(-20, 20)});
  VoxelBitset occupied(index.size());
  const uint64_t marked = VoxelizeMesh(mesh, index, occupied);
  EXPECT_EQ(marked, occupied.Count());
  // Per column the plane rises by at most 0.2 * (0.1 + 0.05) m: 1 or 2 voxels.
  EXPECT_GE(marked, 200u * 200u);
  EXPECT_LE(marked, 2u * 200u * 200u);
  for (uint64_t i = 0; i < index.size(); ++i) {
    const Vector3 c = index.Center(index.FromLinear(i));
    const double distance = std::abs(c.z() - z(c.x(), c.y())) / std::sqrt(1 + 0.01 + 0.0025);
    if (distance < 0.1) {
      EXPECT_TRUE(occupied.Test(i));  // the plane passes inside the cube
    } else if (distance > 0.1 * std::sqrt(3.0) + 1e-6) {
      EXPECT_FALSE(occupied.Test(i));
    }
  }
}

TEST(ReachableSpace, Errors) {
  const Eigen::AlignedBox3d box = Box({-1, -1, -1}, {5, 5, 3});
  const auto mesh = BoxSurface({0.125, 0.125, 0.125}, {4.125, 4.125, 2.125});
  const auto outside = ReachableSpace::Build(mesh, box, 0.25, {7, 0, 0});
  ASSERT_FALSE(outside.ok());
  EXPECT_NE(outside.reason().find("outside the task box"), std::string::npos) << outside.reason();
  const auto in_wall = ReachableSpace::Build(mesh, box, 0.25, {0.1, 2, 1});
  ASSERT_FALSE(in_wall.ok());
  EXPECT_NE(in_wall.reason().find("touches the mesh"), std::string::npos) << in_wall.reason();
  const auto bad_size = ReachableSpace::Build(mesh, box, 0.0, {2, 2, 1});
  ASSERT_FALSE(bad_size.ok());
  EXPECT_NE(bad_size.reason().find("voxel size"), std::string::npos) << bad_size.reason();
  world::TriangleMesh broken = mesh;
  broken.triangles.emplace_back(0, 1, 99);
  const auto bad_index = ReachableSpace::Build(broken, box, 0.25, {2, 2, 1});
  ASSERT_FALSE(bad_index.ok());
  EXPECT_NE(bad_index.reason().find("triangle 12"), std::string::npos) << bad_index.reason();
}

TEST(ReachableSpace, EmptyMeshReachesTheWholeBox) {
  const auto space =
      ReachableSpace::Build(world::TriangleMesh{}, Box({0, 0, 0}, {2, 2, 1}), 0.25, {1, 1, 0.5});
  ASSERT_TRUE(space.ok()) << space.reason();
  EXPECT_EQ(space->reachable_voxels(), space->index().size());
  EXPECT_EQ(space->occupied_voxels(), 0u);
}

TEST(ReachableCoverage, ObservedShareOfTheReachableVoxels) {
  // The closed room (1575 inside voxels), seen from its centre by a ray along +x.
  const Eigen::AlignedBox3d box = Box({-1, -1, -1}, {5, 5, 3});
  const auto space = ReachableSpace::Build(BoxSurface({0.125, 0.125, 0.125}, {4.125, 4.125, 2.125}),
                                           box, 0.25, {2.0, 2.0, 1.0});
  ASSERT_TRUE(space.ok()) << space.reason();
  CoverageConfig config;
  config.voxel_size_m = 0.25;
  CoverageGrid coverage(config, box);
  EXPECT_EQ(ReachableCoverage(coverage, *space), 0.0);
  // x from 2.125 (index 12) to the wall at 4.125 plus 0.6 = 4.725 (index 22): 11 voxels
  // observed, of which 12..19 are reachable.
  coverage.IntegrateRay({2.125, 2.125, 1.125}, {4.125, 2.125, 1.125});
  EXPECT_EQ(coverage.observed_voxels(), 11u);
  EXPECT_EQ(ObservedReachableVoxels(coverage, *space), 8u);
  EXPECT_DOUBLE_EQ(ReachableCoverage(coverage, *space), 8.0 / 1575.0);
  // Observing every voxel of the box completes it.
  for (uint64_t i = 0; i < coverage.index().size(); ++i) {
    coverage.IntegrateRay({-1.5, -1.5, -1.5},
                          coverage.index().Center(coverage.index().FromLinear(i)));
  }
  EXPECT_DOUBLE_EQ(ReachableCoverage(coverage, *space), 1.0);
}

TEST(ReachableCoverageDeathTest, DifferentGridsAbort) {
  const auto space =
      ReachableSpace::Build(world::TriangleMesh{}, Box({0, 0, 0}, {2, 2, 1}), 0.25, {1, 1, 0.5});
  ASSERT_TRUE(space.ok());
  CoverageConfig config;  // 0.2 m voxels
  const CoverageGrid coverage(config, Box({0, 0, 0}, {2, 2, 1}));
  EXPECT_DEATH(ReachableCoverage(coverage, *space), "different grids");
}

}  // namespace
}  // namespace glocal::evaluation
