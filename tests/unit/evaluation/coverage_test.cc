#include "glocal/evaluation/coverage.h"

#include <cmath>
#include <limits>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "glocal/common/random.h"

namespace glocal::evaluation {
namespace {

Eigen::AlignedBox3d Box(const Vector3& lo, const Vector3& hi) { return {lo, hi}; }

// A row of 0.25 m voxels along x: [0, length] x [0, 0.25] x [0, 0.25].
CoverageGrid Row(double length_m, double truncation_m = 0.6, double max_ray_m = 10.0) {
  CoverageConfig config;
  config.voxel_size_m = 0.25;
  config.truncation_m = truncation_m;
  config.max_ray_length_m = max_ray_m;
  return CoverageGrid(config, Box({0, 0, 0}, {length_m, 0.25, 0.25}));
}

// Indices along x of the observed voxels of a row grid.
std::vector<int> ObservedX(const CoverageGrid& grid) {
  std::vector<int> xs;
  for (uint64_t i = 0; i < grid.index().size(); ++i) {
    if (grid.Observed(i)) xs.push_back(grid.index().FromLinear(i).x());
  }
  return xs;
}

std::vector<int> Range(int first, int last) {
  std::vector<int> v;
  for (int i = first; i <= last; ++i) v.push_back(i);
  return v;
}

TEST(CoverageConfig, ValidateNamesTheField) {
  CoverageConfig config;
  EXPECT_TRUE(ValidateConfig(config).ok());
  config.voxel_size_m = 0.0;
  config.truncation_m = -1.0;
  config.max_ray_length_m = 0.0;
  const ConfigErrors errors = ValidateConfig(config, "coverage");
  ASSERT_EQ(errors.errors().size(), 3u);
  EXPECT_EQ(errors.errors()[0].path, "coverage.voxel_size_m");
  EXPECT_EQ(errors.errors()[0].message, "0: must be > 0");
  EXPECT_EQ(errors.errors()[1].path, "coverage.truncation_m");
  EXPECT_EQ(errors.errors()[2].path, "coverage.max_ray_length_m");
}

TEST(CoverageGrid, RayAlongXMarksUpToTheHitPlusTruncation) {
  CoverageGrid grid = Row(8.0);
  ASSERT_EQ(grid.index().dims(), Eigen::Vector3i(32, 1, 1));
  // From the centre of voxel 0 to a return at x = 3.125 (centre of voxel 12): the band ends
  // at 3.725, inside voxel 14.
  grid.IntegrateRay({0.125, 0.125, 0.125}, {3.125, 0.125, 0.125});
  EXPECT_EQ(ObservedX(grid), Range(0, 14));
  EXPECT_EQ(grid.observed_voxels(), 15u);
  EXPECT_DOUBLE_EQ(grid.observed_volume_m3(), 15 * 0.25 * 0.25 * 0.25);
  EXPECT_DOUBLE_EQ(grid.box_volume_m3(), 8.0 * 0.25 * 0.25);
  EXPECT_DOUBLE_EQ(grid.coverage(), 15.0 / 32.0);
  // Backwards from voxel 20 to a return at x = 4.125: the band ends at 3.525 (voxel 14).
  grid.IntegrateRay({5.125, 0.125, 0.125}, {4.125, 0.125, 0.125});
  EXPECT_EQ(ObservedX(grid), Range(0, 20));
  EXPECT_EQ(grid.rays(), 2u);
}

TEST(CoverageGrid, ZeroTruncationEndsAtTheHitVoxel) {
  CoverageGrid grid = Row(8.0, /*truncation_m=*/0.0);
  grid.IntegrateRay({0.125, 0.125, 0.125}, {3.125, 0.125, 0.125});
  EXPECT_EQ(ObservedX(grid), Range(0, 12));
}

TEST(CoverageGrid, ARayEndingOnAFaceMarksTheVoxelBeyond) {
  // Voxels are half-open: the end point x = 1.0 belongs to voxel 4 ([1.0, 1.25)).
  CoverageGrid forward = Row(8.0, /*truncation_m=*/0.0);
  forward.IntegrateRay({0.125, 0.125, 0.125}, {1.0, 0.125, 0.125});
  EXPECT_EQ(ObservedX(forward), Range(0, 4));
  // Backwards the end x = 1.0 is still in voxel 4, which the ray enters right there.
  CoverageGrid backward = Row(8.0, /*truncation_m=*/0.0);
  backward.IntegrateRay({2.125, 0.125, 0.125}, {1.0, 0.125, 0.125});
  EXPECT_EQ(ObservedX(backward), Range(4, 8));
}

TEST(CoverageGrid, LongRaysAreCutAtMaxRangeWithoutSurfaceBand) {
  {
    CoverageGrid grid = Row(20.0);
    // 15 m: cut at 10 m, x = 10.125 lies in voxel 40; no band.
    grid.IntegrateRay({0.125, 0.125, 0.125}, {15.125, 0.125, 0.125});
    EXPECT_EQ(ObservedX(grid), Range(0, 40));
  }
  {
    CoverageGrid grid = Row(20.0);
    // 9 m: a hit, band to 9.725 (voxel 38).
    grid.IntegrateRay({0.125, 0.125, 0.125}, {9.125, 0.125, 0.125});
    EXPECT_EQ(ObservedX(grid), Range(0, 38));
  }
  {
    CoverageGrid grid = Row(20.0);
    // Exactly max range still is a hit: band to 10.725 (voxel 42).
    grid.IntegrateRay({0.125, 0.125, 0.125}, {10.125, 0.125, 0.125});
    EXPECT_EQ(ObservedX(grid), Range(0, 42));
  }
}

TEST(CoverageGrid, VoxelsOutsideTheBoxAreIgnored) {
  {
    CoverageGrid grid = Row(4.0);                                     // 16 voxels
    grid.IntegrateRay({0.125, 0.125, 0.125}, {3.625, 0.125, 0.125});  // band ends past the box
    EXPECT_EQ(ObservedX(grid), Range(0, 15));
  }
  {
    CoverageGrid grid = Row(4.0);
    // The sensor 5 m before the box: only voxels from the entry on, up to 1.725 (voxel 6).
    grid.IntegrateRay({-5.0, 0.125, 0.125}, {1.125, 0.125, 0.125});
    EXPECT_EQ(ObservedX(grid), Range(0, 6));
  }
  {
    CoverageGrid grid = Row(4.0);
    grid.IntegrateRay({-1.0, 5.0, 0.125}, {3.0, 5.0, 0.125});       // passes beside the box
    grid.IntegrateRay({-1.0, 0.125, 0.125}, {-3.0, 0.125, 0.125});  // points away from it
    grid.IntegrateRay({5.0, 0.125, 0.125}, {4.0, 0.125, 0.125});    // the band stops at 3.4
    EXPECT_EQ(ObservedX(grid), Range(13, 15));
  }
}

TEST(CoverageGrid, SkipsNonFiniteAndZeroLengthPoints) {
  CoverageGrid grid = Row(4.0);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<float> x = {nan, inf, 0.0f, 1.0f};
  const std::vector<float> y = {0.0f, 0.0f, 0.0f, 0.0f};
  const std::vector<float> z = {0.0f, 0.0f, 0.0f, 0.0f};
  const Transform T_W_S(Eigen::Translation3d(0.125, 0.125, 0.125));
  grid.IntegrateScan(T_W_S, x, y, z);
  EXPECT_EQ(grid.skipped_points(), 3u);
  EXPECT_EQ(grid.rays(), 1u);
  EXPECT_EQ(grid.scans(), 1u);
  EXPECT_EQ(ObservedX(grid), Range(0, 6));  // 0.125 + 1 + 0.6 = 1.725
}

// Does the segment o + t d, t in [0, length], touch the box grown by eps?
bool SegmentTouchesBox(const Vector3& o, const Vector3& d, double length,
                       const Eigen::AlignedBox3d& box, double eps) {
  double t0 = 0.0;
  double t1 = length;
  for (int k = 0; k < 3; ++k) {
    const double lo = box.min()[k] - eps;
    const double hi = box.max()[k] + eps;
    if (d[k] == 0.0) {
      if (o[k] < lo || o[k] > hi) return false;
      continue;
    }
    double a = (lo - o[k]) / d[k];
    double b = (hi - o[k]) / d[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  return t0 <= t1;
}

TEST(CoverageGrid, TraversalIsExactOnRandomRays) {
  CoverageConfig config;
  config.voxel_size_m = 0.2;
  config.truncation_m = 0.0;
  config.max_ray_length_m = 100.0;
  const Eigen::AlignedBox3d box(Vector3(-2, -1.5, -1), Vector3(3, 2.5, 1));
  Rng rng(7, "coverage_test");
  for (int ray = 0; ray < 60; ++ray) {
    CoverageGrid grid(config, box);
    const Vector3 o(rng.Uniform(-3, 4), rng.Uniform(-2.5, 3.5), rng.Uniform(-1.5, 1.5));
    const Vector3 p(rng.Uniform(-3, 4), rng.Uniform(-2.5, 3.5), rng.Uniform(-1.5, 1.5));
    grid.IntegrateRay(o, p);
    const double length = (p - o).norm();
    const Vector3 d = (p - o) / length;
    // Dense samples along the ray: every voxel they fall in must be marked (nothing skipped).
    std::set<uint64_t> sampled;
    const int n = static_cast<int>(length / (config.voxel_size_m / 200.0)) + 2;
    for (int i = 0; i <= n; ++i) {
      const auto linear = grid.index().Linear(grid.index().IndexOf(o + d * (length * i / n)));
      if (linear) sampled.insert(*linear);
    }
    for (uint64_t linear : sampled) EXPECT_TRUE(grid.Observed(linear)) << "ray " << ray;
    // And every marked voxel is touched by the segment (nothing extra but ties at faces).
    uint64_t marked = 0;
    for (uint64_t i = 0; i < grid.index().size(); ++i) {
      if (!grid.Observed(i)) continue;
      ++marked;
      const Vector3 c = grid.index().Center(grid.index().FromLinear(i));
      const Eigen::AlignedBox3d voxel(c - Vector3::Constant(0.1), c + Vector3::Constant(0.1));
      EXPECT_TRUE(SegmentTouchesBox(o, d, length, voxel, 1e-9)) << "ray " << ray;
    }
    EXPECT_EQ(marked, grid.observed_voxels());
  }
}

TEST(CoverageGrid, ScanUsesTheSensorPose) {
  CoverageConfig config;
  const Eigen::AlignedBox3d box(Vector3(-5, -5, -2), Vector3(5, 5, 2));
  CoverageGrid scan_grid(config, box);
  CoverageGrid ray_grid(config, box);
  const Transform T_W_S =
      MakeTransform(Vector3(1.0, 0.5, 0.3), Quaternion(Eigen::AngleAxisd(1.0, Vector3::UnitZ()) *
                                                       Eigen::AngleAxisd(-0.2, Vector3::UnitY()) *
                                                       Eigen::AngleAxisd(0.3, Vector3::UnitX())));
  Rng rng(3, "scan");
  std::vector<float> x, y, z;
  for (int i = 0; i < 500; ++i) {
    x.push_back(static_cast<float>(rng.Uniform(-12, 12)));
    y.push_back(static_cast<float>(rng.Uniform(-12, 12)));
    z.push_back(static_cast<float>(rng.Uniform(-3, 3)));
  }
  scan_grid.IntegrateScan(T_W_S, x, y, z);
  for (size_t i = 0; i < x.size(); ++i) {
    ray_grid.IntegrateRay(T_W_S.translation(), T_W_S * Vector3(x[i], y[i], z[i]));
  }
  EXPECT_GT(scan_grid.observed_voxels(), 1000u);
  EXPECT_EQ(scan_grid.observed_voxels(), ray_grid.observed_voxels());
  EXPECT_EQ(scan_grid.observed().words(), ray_grid.observed().words());
}

// A horizontal 360-degree fan from (2, 2, z) to the walls of the room [0, 4] x [0, 4], in the
// frame of a sensor yawed by 0.3 rad.
void ScanRoomLayer(CoverageGrid& grid, double z) {
  const Transform T_W_S = MakeTransform(Vector3(2, 2, z), YawRotation(0.3));
  std::vector<float> x, y, zs;
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    const Vector3 d(std::cos(a), std::sin(a), 0.0);
    double t = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 2; ++k) {
      if (d[k] > 1e-12) t = std::min(t, (4.0 - 2.0) / d[k]);
      if (d[k] < -1e-12) t = std::min(t, (0.0 - 2.0) / d[k]);
    }
    const Vector3 p_S = T_W_S.inverse() * (T_W_S.translation() + t * d);
    x.push_back(static_cast<float>(p_S.x()));
    y.push_back(static_cast<float>(p_S.y()));
    zs.push_back(static_cast<float>(p_S.z()));
  }
  grid.IntegrateScan(T_W_S, x, y, zs);
}

TEST(CoverageGrid, RoomCoverageMatchesTheHandCount) {
  // The room 4 x 4 x 2 m is the task box: 16 x 16 x 8 voxels of 0.25 m. Each horizontal fan
  // at a layer's centre height observes exactly that layer's 256 voxels (rays stop at the
  // walls plus truncation, beyond the box).
  CoverageConfig config;
  config.voxel_size_m = 0.25;
  CoverageGrid grid(config, Box({0, 0, 0}, {4, 4, 2}));
  ASSERT_EQ(grid.index().size(), 2048u);
  for (int layer = 0; layer < 8; ++layer) {
    ScanRoomLayer(grid, 0.125 + 0.25 * layer);
    EXPECT_EQ(grid.observed_voxels(), 256u * (layer + 1)) << "after layer " << layer;
    EXPECT_DOUBLE_EQ(grid.coverage(), (layer + 1) / 8.0);
    for (uint64_t i = 0; i < grid.index().size(); ++i) {
      EXPECT_EQ(grid.Observed(i), grid.index().FromLinear(i).z() <= layer);
    }
  }
  EXPECT_DOUBLE_EQ(grid.observed_volume_m3(), 32.0);
  EXPECT_DOUBLE_EQ(grid.coverage(), 1.0);
  EXPECT_EQ(grid.scans(), 8u);
}

TEST(CoverageGrid, CoverageIsVoxelVolumeOverBoxVolume) {
  // [0, 0.5]^3 with 0.2 m voxels holds 3^3 voxels (centres up to 0.5) = 0.216 m^3 > 0.125 m^3.
  CoverageConfig config;
  CoverageGrid grid(config, Box({0, 0, 0}, {0.5, 0.5, 0.5}));
  ASSERT_EQ(grid.index().size(), 27u);
  for (uint64_t i = 0; i < 27; ++i) {
    grid.IntegrateRay({-1, -1, -1}, grid.index().Center(grid.index().FromLinear(i)));
  }
  EXPECT_EQ(grid.observed_voxels(), 27u);
  EXPECT_NEAR(grid.box_volume_m3(), 0.125, 1e-15);
  EXPECT_NEAR(grid.coverage(), 0.216 / 0.125, 1e-12);
}

TEST(CoverageGrid, MemoryIsOneBitPerVoxel) {
  CoverageConfig config;
  CoverageGrid maze(config, Box({-20, -20, -1.5}, {20, 20, 1.5}));
  EXPECT_EQ(maze.index().size(), 600000u);
  EXPECT_EQ(maze.memory_bytes(), 600000u / 8u);
}

}  // namespace
}  // namespace glocal::evaluation
