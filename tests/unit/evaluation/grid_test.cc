#include "glocal/evaluation/grid.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace glocal::evaluation {
namespace {

Eigen::AlignedBox3d Box(const Vector3& lo, const Vector3& hi) { return {lo, hi}; }

TEST(GridIndex, WholeNumberOfVoxelsFillsTheBoxExactly) {
  const GridIndex grid(Box({-20, -20, -1.5}, {20, 20, 1.5}), 0.2);
  EXPECT_EQ(grid.dims(), Eigen::Vector3i(200, 200, 15));
  EXPECT_EQ(grid.size(), 200u * 200u * 15u);
  EXPECT_TRUE(grid.VoxelBounds().min().isApprox(Vector3(-20, -20, -1.5)));
  EXPECT_TRUE(grid.VoxelBounds().max().isApprox(Vector3(20, 20, 1.5)));
  EXPECT_NEAR(grid.voxel_volume_m3(), 0.008, 1e-15);
}

TEST(GridIndex, HoldsExactlyTheVoxelsWhoseCentreIsInTheBox) {
  // Extent 0.5 with 0.2 m voxels: centres 0.1, 0.3 and 0.5; the last lies on the max face
  // and counts (closed box). 0.49 drops it, 0.51 keeps it, 0.69 still has three.
  for (const auto& [extent, expected] : std::vector<std::pair<double, int>>{
           {0.5, 3}, {0.49, 2}, {0.51, 3}, {0.69, 3}, {0.71, 4}, {0.1, 1}, {0.2, 1}}) {
    const Eigen::AlignedBox3d box(Vector3(1, 2, 3), Vector3(1 + extent, 2.6, 3.6));
    const GridIndex grid(box, 0.2);
    EXPECT_EQ(grid.dims().x(), expected) << "extent " << extent;
    for (int i = 0; i < grid.dims().x(); ++i) {
      EXPECT_TRUE(box.contains(grid.Center({i, 0, 0}))) << "extent " << extent << " voxel " << i;
    }
    EXPECT_FALSE(box.contains(grid.Center({grid.dims().x(), 0, 0}))) << "extent " << extent;
  }
}

TEST(GridIndex, CheckRejectsWhatCannotMakeAGrid) {
  const Eigen::AlignedBox3d box(Vector3(0, 0, 0), Vector3(1, 1, 1));
  EXPECT_TRUE(GridIndex::Check(box, 0.2).ok());
  EXPECT_FALSE(GridIndex::Check(box, 0.0).ok());
  EXPECT_FALSE(GridIndex::Check(box, -0.2).ok());
  EXPECT_FALSE(GridIndex::Check(box, std::numeric_limits<double>::quiet_NaN()).ok());
  EXPECT_FALSE(GridIndex::Check(Eigen::AlignedBox3d(), 0.2).ok());  // empty
  const Status thin = GridIndex::Check(Box({0, 0, 0}, {1, 1, 0.09}), 0.2);
  ASSERT_FALSE(thin.ok());
  EXPECT_NE(thin.reason().find("thinner than half a voxel on axis 2"), std::string::npos);
  const Status huge = GridIndex::Check(Box({-1000, -1000, -1000}, {1000, 1000, 1000}), 0.2);
  ASSERT_FALSE(huge.ok());
  EXPECT_NE(huge.reason().find("more than the limit"), std::string::npos) << huge.reason();
}

TEST(GridIndex, VoxelsAreHalfOpenAndIndexOfFloors) {
  // 0.25 is exact in binary, so the faces are exact too.
  const GridIndex grid(Box({0, 0, 0}, {2, 1, 1}), 0.25);
  ASSERT_EQ(grid.dims(), Eigen::Vector3i(8, 4, 4));
  EXPECT_EQ(grid.IndexOf({0.0, 0.0, 0.0}), Eigen::Vector3i(0, 0, 0));
  EXPECT_EQ(grid.IndexOf({0.25, 0.2499, 0.5}), Eigen::Vector3i(1, 0, 2));  // a face: the upper
  EXPECT_EQ(grid.IndexOf({-0.01, 0.1, 0.1}), Eigen::Vector3i(-1, 0, 0));
  EXPECT_FALSE(grid.Linear(grid.IndexOf({-0.01, 0.1, 0.1})).has_value());
  // The max face belongs to the voxel beyond the grid.
  EXPECT_EQ(grid.IndexOf({2.0, 0.1, 0.1}).x(), 8);
  EXPECT_FALSE(grid.Linear(grid.IndexOf({2.0, 0.1, 0.1})).has_value());
  // Far and non-finite points stay well defined and outside.
  EXPECT_EQ(grid.IndexOf({1e300, -1e300, std::nan("")}), Eigen::Vector3i(8, -1, -1));
  EXPECT_EQ(grid.Center({0, 0, 0}), Vector3(0.125, 0.125, 0.125));
  EXPECT_EQ(grid.Center({7, 3, 3}), Vector3(1.875, 0.875, 0.875));
  EXPECT_EQ(grid.IndexOf(grid.Center({5, 2, 1})), Eigen::Vector3i(5, 2, 1));
}

TEST(GridIndex, LinearIsXFastestAndRoundTrips) {
  const GridIndex grid(Box({0, 0, 0}, {1.0, 0.75, 0.5}), 0.25);
  ASSERT_EQ(grid.dims(), Eigen::Vector3i(4, 3, 2));
  EXPECT_EQ(grid.Linear({0, 0, 0}), 0u);
  EXPECT_EQ(grid.Linear({1, 0, 0}), 1u);
  EXPECT_EQ(grid.Linear({0, 1, 0}), 4u);
  EXPECT_EQ(grid.Linear({0, 0, 1}), 12u);
  EXPECT_EQ(grid.Linear({3, 2, 1}), 23u);
  EXPECT_FALSE(grid.Linear({4, 0, 0}).has_value());
  EXPECT_FALSE(grid.Linear({0, -1, 0}).has_value());
  EXPECT_FALSE(grid.Linear({0, 0, 2}).has_value());
  for (uint64_t i = 0; i < grid.size(); ++i) EXPECT_EQ(grid.Linear(grid.FromLinear(i)), i);
}

TEST(GridIndex, EqualityMeansSameVoxels) {
  const Eigen::AlignedBox3d box(Vector3(0, 0, 0), Vector3(1, 1, 1));
  EXPECT_TRUE(GridIndex(box, 0.2) == GridIndex(box, 0.2));
  EXPECT_FALSE(GridIndex(box, 0.2) == GridIndex(box, 0.25));
  EXPECT_FALSE(GridIndex(box, 0.2) == GridIndex(Box({0, 0, 0.2}, {1, 1, 1}), 0.2));
}

TEST(VoxelBitset, SetTestCount) {
  VoxelBitset a(130);
  VoxelBitset b(130);
  EXPECT_EQ(a.Count(), 0u);
  EXPECT_TRUE(a.Set(0));
  EXPECT_FALSE(a.Set(0));  // already set
  EXPECT_TRUE(a.Set(64));
  EXPECT_TRUE(a.Set(129));
  EXPECT_TRUE(a.Test(64));
  EXPECT_FALSE(a.Test(63));
  EXPECT_EQ(a.Count(), 3u);
  b.Set(64);
  b.Set(100);
  b.Set(129);
  EXPECT_EQ(a.CountAnd(b), 2u);
  EXPECT_EQ(a.memory_bytes(), 3u * 8u);
}

}  // namespace
}  // namespace glocal::evaluation
