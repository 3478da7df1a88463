// Derived submap data: ESDF, compact distances, isosurface points and normals, observed mask and
// bounds, pose lookup by time.

#include "glocal/submaps/submap_data.h"

#include <gtest/gtest.h>

#include "glocal/submaps/registration_cost.h"
#include "glocal/voxel/queries.h"
#include "test_support.h"

namespace glocal::submaps {
namespace {

TEST(SubmapData, MazeSubmapsHaveSurfaceMaskAndBounds) {
  const std::vector<ProcessedSubmap>& submaps = test::MazeSubmaps();
  ASSERT_GE(submaps.size(), 9u);  // 60 s cut every 6 s
  for (size_t i = 0; i < submaps.size(); ++i) {
    const ProcessedSubmap& s = submaps[i];
    EXPECT_EQ(s.id(), i);
    EXPECT_GT(s.surface_M.size(), 1000u) << "submap " << i;
    EXPECT_EQ(s.esdf.num_blocks(), s.submap.tsdf.num_blocks());
    EXPECT_FALSE(s.observed_bounds_M.isEmpty());
    // Every isosurface point lies near the zero crossing of its own TSDF.
    size_t checked = 0;
    for (size_t k = 0; k < s.surface_M.size(); k += 97) {
      const std::optional<float> d = voxel::TsdfDistanceAt(
          s.submap.tsdf, s.surface_M[k].cast<double>(), voxel::Interpolation::kTrilinear);
      if (!d) continue;
      EXPECT_LT(std::abs(*d), 0.1f) << "submap " << i << " point " << k;
      ++checked;
    }
    EXPECT_GT(checked, 10u);
    // A normal for every isosurface point, as SurfaceNormal gives it, and nearly all have one.
    ASSERT_EQ(s.surface_normals_M.size(), s.surface_M.size());
    size_t with_normal = 0;
    for (size_t k = 0; k < s.surface_M.size(); ++k) {
      const std::optional<Eigen::Vector3d> n =
          SurfaceNormal(s.submap.tsdf, s.surface_M[k].cast<double>());
      ASSERT_EQ(s.surface_normals_M[k].has_value(), n.has_value()) << "point " << k;
      if (!n) continue;
      EXPECT_EQ(*s.surface_normals_M[k], *n);
      ++with_normal;
    }
    EXPECT_GT(with_normal, s.surface_M.size() / 2) << "submap " << i;
    // The compact distances are the TSDF's observed distances, voxel for voxel.
    s.submap.tsdf.ForEachBlock([&](const voxel::TsdfBlock& b) {
      const voxel::Block<voxel::DistanceVoxel>* d = s.distances.Find(b.index());
      for (int32_t v = 0; v < s.grid().voxels_per_block(); ++v) {
        if (!b.at(v).observed()) {
          EXPECT_TRUE(d == nullptr || !d->at(v).observed());
          continue;
        }
        ASSERT_NE(d, nullptr);
        EXPECT_EQ(d->at(v).distance_m(), b.at(v).distance_m());
      }
    });
    // The mask holds exactly the observed voxels.
    size_t observed = 0;
    s.submap.tsdf.ForEachBlock([&](const voxel::TsdfBlock& b) {
      for (int32_t v = 0; v < s.grid().voxels_per_block(); ++v) {
        const voxel::VoxelIndex g = s.grid().GlobalOf(b.index(), s.grid().Unlinear(v));
        EXPECT_EQ(s.Observed(g), b.at(v).observed());
        if (b.at(v).observed()) {
          ++observed;
          EXPECT_TRUE(s.observed_bounds_M.contains(s.grid().Center(g).cast<float>()));
        }
      }
    });
    size_t masked = 0;
    for (const auto& [index, bits] : s.observed) masked += bits.count();
    EXPECT_EQ(masked, observed);
  }
}

TEST(SubmapData, SensorPoseByZeroOrderHold) {
  const ProcessedSubmap& s = test::MazeSubmaps()[3];
  ASSERT_GE(s.submap.scan_stamps.size(), 3u);
  const SimTime t1 = s.submap.scan_stamps[1];
  const SimTime between = t1 + SimTime::FromSeconds(0.05);
  ASSERT_TRUE(s.SensorPoseAt(between).has_value());
  EXPECT_TRUE(s.SensorPoseAt(between)->isApprox(s.submap.T_O_S[1]));
  EXPECT_TRUE(s.SensorPoseAt(t1)->isApprox(s.submap.T_O_S[1]));
  EXPECT_FALSE(s.SensorPoseAt(s.submap.start - SimTime::FromSeconds(0.01)).has_value());
  EXPECT_FALSE(s.SensorPoseAt(s.submap.end + SimTime::FromSeconds(0.01)).has_value());
}

}  // namespace
}  // namespace glocal::submaps
