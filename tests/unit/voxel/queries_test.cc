#include "glocal/voxel/queries.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <vector>

#include "glocal/common/random.h"
#include "glocal/voxel/esdf.h"

namespace glocal::voxel {
namespace {

using Eigen::Vector3d;

LayerConfig MakeLayerConfig(double voxel_size_m, int32_t voxels_per_side) {
  LayerConfig c;
  c.voxel_size_m = voxel_size_m;
  c.voxels_per_side = voxels_per_side;
  return c;
}

TsdfVoxel Observed(double distance_m) {
  TsdfVoxel v;
  v.observations = 1;
  v.weight = kWeightScale;
  v.weighted_distance = std::llround(distance_m * kDistanceScale) * int64_t{kWeightScale};
  return v;
}

Vector3d RandomPoint(Rng& rng, double half_extent_m) {
  return {rng.Uniform(-half_extent_m, half_extent_m), rng.Uniform(-half_extent_m, half_extent_m),
          rng.Uniform(-half_extent_m, half_extent_m)};
}

std::vector<VoxelIndex> Cast(const Grid& grid, const Vector3d& a, const Vector3d& b) {
  std::vector<VoxelIndex> out;
  const size_t n = CastRay(grid, a, b, [&](const VoxelIndex& v) {
    out.push_back(v);
    return true;
  });
  EXPECT_EQ(n, out.size());
  return out;
}

// Reference for random rays: every crossing of a grid plane, sorted by ray parameter; the voxel
// of each piece between consecutive crossings is floor() of its midpoint. Independent of the
// DDA's incremental bookkeeping.
std::vector<VoxelIndex> CrossingReference(const Grid& grid, const Vector3d& a, const Vector3d& b) {
  const Vector3d pa = a * grid.inv_voxel_size();
  const Vector3d d = b * grid.inv_voxel_size() - pa;
  std::vector<double> ts = {0.0, 1.0};
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0.0) continue;
    const double lo = std::min(pa[i], pa[i] + d[i]);
    const double hi = std::max(pa[i], pa[i] + d[i]);
    for (double k = std::floor(lo) + 1.0; k <= hi; k += 1.0) ts.push_back((k - pa[i]) / d[i]);
  }
  std::sort(ts.begin(), ts.end());
  std::vector<VoxelIndex> out = {grid.VoxelOf(a)};
  auto add = [&](const VoxelIndex& v) {
    if (v != out.back()) out.push_back(v);
  };
  for (size_t i = 0; i + 1 < ts.size(); ++i) {
    if (ts[i + 1] <= ts[i]) continue;
    const double mid = 0.5 * (ts[i] + ts[i + 1]);
    add((pa + mid * d).array().floor().cast<int32_t>().matrix());
  }
  add(grid.VoxelOf(b));
  return out;
}

TEST(QueriesCastRayTest, RandomRaysMatchTheCrossingReference) {
  Rng rng(21, "queries_rays");
  for (const double voxel : {0.2, 0.25, 0.37}) {
    const Grid grid(MakeLayerConfig(voxel, 16));
    for (int r = 0; r < 3000; ++r) {
      const Vector3d a = RandomPoint(rng, 3.0);
      const Vector3d b = r % 10 == 0 ? a + RandomPoint(rng, 0.1) : RandomPoint(rng, 3.0);
      const std::vector<VoxelIndex> ray = Cast(grid, a, b);
      ASSERT_EQ(ray, CrossingReference(grid, a, b)) << a.transpose() << " -> " << b.transpose();
      // Generic rays cross one face at a time: consecutive voxels share a face.
      for (size_t i = 1; i < ray.size(); ++i) {
        ASSERT_EQ((ray[i] - ray[i - 1]).cwiseAbs().sum(), 1);
      }
      ASSERT_EQ(static_cast<int>(ray.size()),
                (grid.VoxelOf(b) - grid.VoxelOf(a)).cwiseAbs().sum() + 1);
    }
  }
}

TEST(QueriesCastRayTest, VisitsEveryVoxelAFineSamplingHitsAndNoOther) {
  Rng rng(23, "queries_sampling");
  const Grid grid(MakeLayerConfig(0.2, 16));
  size_t missed = 0;
  for (int r = 0; r < 200; ++r) {
    const Vector3d a = RandomPoint(rng, 2.0);
    const Vector3d b = RandomPoint(rng, 2.0);
    const std::vector<VoxelIndex> ray = Cast(grid, a, b);
    const std::set<VoxelIndex, decltype(&IndexLess)> unique(ray.begin(), ray.end(), IndexLess);
    ASSERT_EQ(unique.size(), ray.size()) << "a voxel was visited twice";
    // Samples every 1e-4 voxel lengths: each sampled voxel comes in the ray's order.
    const int samples = static_cast<int>((b - a).norm() / grid.voxel_size() * 1e4) + 2;
    size_t next = 0;
    std::set<VoxelIndex, decltype(&IndexLess)> sampled(IndexLess);
    for (int s = 0; s <= samples; ++s) {
      const VoxelIndex v = grid.VoxelOf(a + (b - a) * (static_cast<double>(s) / samples));
      sampled.insert(v);
      while (next < ray.size() && ray[next] != v) ++next;
      ASSERT_LT(next, ray.size()) << "sampled voxel " << v.transpose()
                                  << " missing or out of order";
    }
    missed += ray.size() - sampled.size();
  }
  // A voxel the sampling missed is one the segment only clips within a sample step of an edge:
  // about one in 10^4 crossings, so at most a few over all rays.
  EXPECT_LE(missed, 2u);
}

TEST(QueriesCastRayTest, AxisAlignedRays) {
  const Grid grid(MakeLayerConfig(0.2, 16));
  // +x from voxel 0 to voxel 5.
  std::vector<VoxelIndex> expected;
  for (int x = 0; x <= 5; ++x) expected.push_back({x, 0, 0});
  EXPECT_EQ(Cast(grid, {0.1, 0.1, 0.1}, {1.1, 0.1, 0.1}), expected);
  // -x across zero, at negative y.
  expected.clear();
  for (int x = 2; x >= -5; --x) expected.push_back({x, -2, 0});
  EXPECT_EQ(Cast(grid, {0.5, -0.3, 0.1}, {-0.9, -0.3, 0.1}), expected);
  // -z and +y.
  expected.clear();
  for (int z = 1; z >= -4; --z) expected.push_back({0, 0, z});
  EXPECT_EQ(Cast(grid, {0.05, 0.05, 0.35}, {0.05, 0.05, -0.65}), expected);
  expected.clear();
  for (int y = -1; y <= 1; ++y) expected.push_back({3, y, -1});
  EXPECT_EQ(Cast(grid, {0.7, -0.1, -0.1}, {0.7, 0.3, -0.1}), expected);
}

TEST(QueriesCastRayTest, PointsOnFacesBelongToTheVoxelAbove) {
  // 0.25 m voxels: face coordinates are exact in binary.
  const Grid grid(MakeLayerConfig(0.25, 16));
  // In the plane x = 1 (a face between voxels 3 and 4): always voxel x = 4.
  std::vector<VoxelIndex> ray = Cast(grid, {1.0, 0.1, 0.1}, {1.0, 1.9, 0.6});
  ASSERT_FALSE(ray.empty());
  for (const VoxelIndex& v : ray) EXPECT_EQ(v.x(), 4);
  EXPECT_EQ(ray, CrossingReference(grid, {1.0, 0.1, 0.1}, {1.0, 1.9, 0.6}));
  // The same at negative coordinates: x = -0.5 is voxel -2's lower face.
  for (const VoxelIndex& v : Cast(grid, {-0.5, 0.3, -0.2}, {-0.5, -1.3, -0.9})) {
    EXPECT_EQ(v.x(), -2);
  }
  // Along an edge (x = 1, y = 0.5): voxels (4, 2, z).
  std::vector<VoxelIndex> expected;
  for (int z = -2; z <= 1; ++z) expected.push_back({4, 2, z});
  EXPECT_EQ(Cast(grid, {1.0, 0.5, -0.4}, {1.0, 0.5, 0.3}), expected);
  // A ray ending exactly on a face ends in the voxel above it; one leaving downwards from a
  // face starts in the voxel above and steps down at once.
  EXPECT_EQ(Cast(grid, {0.1, 0.1, 0.1}, {0.5, 0.1, 0.1}),
            (std::vector<VoxelIndex>{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}));
  EXPECT_EQ(Cast(grid, {0.5, 0.1, 0.1}, {0.3, 0.1, 0.1}),
            (std::vector<VoxelIndex>{{2, 0, 0}, {1, 0, 0}}));
}

TEST(QueriesCastRayTest, TiesAtEdgesAndCornersStepUpwardAxesFirst) {
  const Grid grid(MakeLayerConfig(0.25, 16));
  // Upwards through the edges at (1, 1) and (2, 2) voxel units: the edge points belong to the
  // diagonal voxels, so no side voxel is visited.
  EXPECT_EQ(Cast(grid, {0.125, 0.125, 0.1}, {0.625, 0.625, 0.1}),
            (std::vector<VoxelIndex>{{0, 0, 0}, {1, 1, 0}, {2, 2, 0}}));
  // Downwards through the same edge: it belongs to the voxel being left.
  EXPECT_EQ(Cast(grid, {0.375, 0.375, 0.1}, {0.125, 0.125, 0.1}),
            (std::vector<VoxelIndex>{{1, 1, 0}, {0, 0, 0}}));
  // Up in x, down in y through the edge (1, 1): its point is in voxel (1, 1), visited between.
  EXPECT_EQ(Cast(grid, {0.125, 0.375, 0.1}, {0.375, 0.125, 0.1}),
            (std::vector<VoxelIndex>{{0, 1, 0}, {1, 1, 0}, {1, 0, 0}}));
  EXPECT_EQ(grid.VoxelOf({0.25, 0.25, 0.1}), VoxelIndex(1, 1, 0));
  // Through a corner, up in x and z, down in y: (1, 1, 1) holds the corner point.
  EXPECT_EQ(Cast(grid, {0.125, 0.375, 0.125}, {0.375, 0.125, 0.375}),
            (std::vector<VoxelIndex>{{0, 1, 0}, {1, 1, 1}, {1, 0, 1}}));
  // At negative coordinates: down in x, up in y through the edge (-1, -1).
  EXPECT_EQ(Cast(grid, {-0.125, -0.375, 0.1}, {-0.375, -0.125, 0.1}),
            (std::vector<VoxelIndex>{{-1, -2, 0}, {-1, -1, 0}, {-2, -1, 0}}));
}

TEST(QueriesCastRayTest, StopsWhenTheVisitorSaysSoAndHandlesPointRays) {
  const Grid grid(MakeLayerConfig(0.2, 16));
  std::vector<VoxelIndex> seen;
  const size_t n =
      CastRay(grid, Vector3d(0.1, 0.1, 0.1), Vector3d(2.1, 0.1, 0.1), [&](const VoxelIndex& v) {
        seen.push_back(v);
        return seen.size() < 3;
      });
  EXPECT_EQ(n, 3u);
  EXPECT_EQ(seen.back(), VoxelIndex(2, 0, 0));
  EXPECT_EQ(Cast(grid, {-0.3, 0.5, 0.7}, {-0.3, 0.5, 0.7}),
            (std::vector<VoxelIndex>{grid.VoxelOf({-0.3, 0.5, 0.7})}));
}

TEST(QueriesCastRayDeathTest, NonFinitePointsAbort) {
  const Grid grid(MakeLayerConfig(0.2, 16));
  const Vector3d nan(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0);
  EXPECT_DEATH(CastRay(grid, Vector3d::Zero(), nan, [](const VoxelIndex&) { return true; }),
               "not finite");
}

// A TSDF whose voxels hold a linear field, over 2^3 blocks around the origin.
TsdfLayer LinearTsdf(double (*field)(const Vector3d&)) {
  TsdfLayer layer(MakeLayerConfig(0.2, 8));
  const Grid& grid = layer.grid();
  for (int z = -1; z <= 0; ++z) {
    for (int y = -1; y <= 0; ++y) {
      for (int x = -1; x <= 0; ++x) {
        TsdfBlock& block = layer.Allocate({x, y, z});
        for (int32_t i = 0; i < grid.voxels_per_block(); ++i) {
          block.at(i) =
              Observed(field(grid.Center(grid.GlobalOf(block.index(), grid.Unlinear(i)))));
          ++block.used;
        }
      }
    }
  }
  return layer;
}

double LinearField(const Vector3d& p) { return 0.05 + 0.1 * p.x() - 0.07 * p.y() + 0.03 * p.z(); }

TEST(QueriesTsdfTest, NearestIsTheVoxelContainingThePoint) {
  const TsdfLayer layer = LinearTsdf(&LinearField);
  Rng rng(31, "queries_nearest");
  for (int i = 0; i < 2000; ++i) {
    const Vector3d p = RandomPoint(rng, 1.6);
    const std::optional<float> d = TsdfDistanceAt(layer, p, Interpolation::kNearest);
    ASSERT_TRUE(d.has_value());
    EXPECT_EQ(*d, layer.FindVoxel(layer.grid().VoxelOf(p))->distance_m());
    EXPECT_NEAR(*d, LinearField(layer.grid().Center(layer.grid().VoxelOf(p))), 1e-4);
  }
  // On a face the voxel above it answers.
  EXPECT_NEAR(*TsdfDistanceAt(layer, {0.4, 0.1, 0.1}, Interpolation::kNearest),
              LinearField({0.5, 0.1, 0.1}), 1e-4);
}

TEST(QueriesTsdfTest, TrilinearIsExactOnALinearField) {
  const TsdfLayer layer = LinearTsdf(&LinearField);
  Rng rng(33, "queries_trilinear");
  // Inside the centres of the outermost voxels all 8 neighbours exist.
  for (int i = 0; i < 2000; ++i) {
    const Vector3d p = RandomPoint(rng, 1.5);
    const std::optional<float> d = TsdfDistanceAt(layer, p, Interpolation::kTrilinear);
    ASSERT_TRUE(d.has_value()) << p.transpose();
    // Quantization of the stored distances (1/16384 m) is the only error.
    EXPECT_NEAR(*d, LinearField(p), 1e-4) << p.transpose();
  }
  // At a voxel centre it is that voxel's value.
  const Vector3d centre = layer.grid().Center({2, -3, 1});
  EXPECT_NEAR(*TsdfDistanceAt(layer, centre, Interpolation::kTrilinear),
              layer.FindVoxel({2, -3, 1})->distance_m(), 1e-6);
}

TEST(QueriesTsdfTest, UnobservedOrUnallocatedVoxelsGiveNothing) {
  TsdfLayer layer = LinearTsdf(&LinearField);
  const Grid& grid = layer.grid();
  *layer.FindVoxel({2, 2, 2}) = TsdfVoxel();  // never observed
  const Vector3d centre = grid.Center({2, 2, 2});
  EXPECT_FALSE(TsdfDistanceAt(layer, centre, Interpolation::kNearest));
  // Each of the 8 cells of centres around voxel (2, 2, 2)'s centre needs it.
  for (int corner = 0; corner < 8; ++corner) {
    const Vector3d offset(corner & 1 ? 0.05 : -0.05, corner & 2 ? 0.05 : -0.05,
                          corner & 4 ? 0.05 : -0.05);
    EXPECT_FALSE(TsdfDistanceAt(layer, centre + offset, Interpolation::kTrilinear));
  }
  EXPECT_TRUE(TsdfDistanceAt(layer, centre + Vector3d(0.25, 0.0, 0.0), Interpolation::kTrilinear));
  // Outside the blocks (x >= 1.6 m); near the boundary trilinear needs the missing block too.
  EXPECT_FALSE(TsdfDistanceAt(layer, {1.7, 0.0, 0.0}, Interpolation::kNearest));
  EXPECT_TRUE(TsdfDistanceAt(layer, {1.55, 0.0, 0.0}, Interpolation::kNearest));
  EXPECT_FALSE(TsdfDistanceAt(layer, {1.55, 0.0, 0.0}, Interpolation::kTrilinear));
}

// An ESDF layer with linear fields written directly; voxel (0, 0, 0) is left unknown.
EsdfLayer LinearEsdf() {
  EsdfLayer layer(MakeLayerConfig(0.2, 8));
  const Grid& grid = layer.grid();
  for (int z = -1; z <= 0; ++z) {
    for (int y = -1; y <= 0; ++y) {
      for (int x = -1; x <= 0; ++x) {
        EsdfBlock& block = layer.Allocate({x, y, z});
        for (int32_t i = 0; i < grid.voxels_per_block(); ++i) {
          const Vector3d c = grid.Center(grid.GlobalOf(block.index(), grid.Unlinear(i)));
          EsdfVoxel& v = block.at(i);
          v.distance_m = static_cast<float>(1.0 + 0.2 * c.x() - 0.1 * c.y() + 0.3 * c.z());
          v.conservative_distance_m = static_cast<float>(0.5 - 0.1 * c.x() + 0.05 * c.z());
          v.state = VoxelState::kFree;
        }
      }
    }
  }
  layer.FindVoxel({0, 0, 0})->state = VoxelState::kUnknown;
  layer.FindVoxel({1, 0, 0})->state = VoxelState::kOccupied;
  return layer;
}

TEST(QueriesEsdfTest, TrilinearIsExactOnALinearFieldUnderBothPolicies) {
  const EsdfLayer layer = LinearEsdf();
  Rng rng(35, "queries_esdf");
  for (int i = 0; i < 2000; ++i) {
    const Vector3d p = RandomPoint(rng, 1.5);
    const std::optional<float> optimistic =
        EsdfDistanceAt(layer, p, Interpolation::kTrilinear, UnknownSpace::kOptimistic);
    const std::optional<float> conservative =
        EsdfDistanceAt(layer, p, Interpolation::kTrilinear, UnknownSpace::kConservative);
    ASSERT_TRUE(optimistic && conservative);
    EXPECT_NEAR(*optimistic, 1.0 + 0.2 * p.x() - 0.1 * p.y() + 0.3 * p.z(), 1e-5);
    EXPECT_NEAR(*conservative, 0.5 - 0.1 * p.x() + 0.05 * p.z(), 1e-5);
  }
}

TEST(QueriesEsdfTest, NearestReadsTheContainingVoxelAndNeedsOnlyAllocation) {
  const EsdfLayer layer = LinearEsdf();
  const Vector3d p(0.05, 0.15, 0.1);  // voxel (0, 0, 0), unknown but allocated
  EXPECT_EQ(*EsdfDistanceAt(layer, p, Interpolation::kNearest, UnknownSpace::kOptimistic),
            layer.FindVoxel({0, 0, 0})->distance_m);
  EXPECT_EQ(*EsdfDistanceAt(layer, p, Interpolation::kNearest, UnknownSpace::kConservative),
            layer.FindVoxel({0, 0, 0})->conservative_distance_m);
  for (const UnknownSpace policy : {UnknownSpace::kOptimistic, UnknownSpace::kConservative}) {
    EXPECT_FALSE(EsdfDistanceAt(layer, {0.0, 0.0, 1.65}, Interpolation::kNearest, policy));
    EXPECT_FALSE(EsdfDistanceAt(layer, {0.0, 0.0, 1.55}, Interpolation::kTrilinear, policy));
    EXPECT_TRUE(EsdfDistanceAt(layer, {0.0, 0.0, 1.45}, Interpolation::kTrilinear, policy));
  }
}

TEST(QueriesEsdfTest, StateAtIsTheContainingVoxelsState) {
  const EsdfLayer layer = LinearEsdf();
  EXPECT_EQ(StateAt(layer, {0.1, 0.1, 0.1}), VoxelState::kUnknown);
  EXPECT_EQ(StateAt(layer, {0.2, 0.1, 0.1}), VoxelState::kOccupied);  // face: voxel above
  EXPECT_EQ(StateAt(layer, {-0.1, 0.1, 0.1}), VoxelState::kFree);
  EXPECT_EQ(StateAt(layer, {5.0, 0.1, 0.1}), VoxelState::kUnknown);  // no block
}

// A 6x3x3-block map (0.2 m voxels, 8 per block: x in [0, 9.6), y and z in [0, 4.8)) with a wall
// filling x >= 4.9 m (TSDF distance 5 - x), everything observed except, optionally, the slab
// y >= 4.1 m. Occupied voxels: x index >= 24 (centres from 4.9 m).
struct WallMap {
  explicit WallMap(bool unknown_slab) : tsdf(MakeLayerConfig(0.2, 8)), esdf(tsdf.config()) {
    const Grid& grid = tsdf.grid();
    for (int z = 0; z < 3; ++z) {
      for (int y = 0; y < 3; ++y) {
        for (int x = 0; x < 6; ++x) {
          TsdfBlock& block = tsdf.Allocate({x, y, z});
          for (int32_t i = 0; i < grid.voxels_per_block(); ++i) {
            const VoxelIndex v = grid.GlobalOf(block.index(), grid.Unlinear(i));
            if (unknown_slab && v.y() >= 20) continue;
            block.at(i) = Observed(std::clamp(5.0 - grid.Center(v).x(), -0.6, 0.6));
            ++block.used;
          }
        }
      }
    }
    EsdfConfig config;
    config.max_distance_m = 3.0;
    EsdfIntegrator(config).Update(tsdf, esdf);
    // Obstacle centres of the map and of a one-voxel shell of unknown space around it: for
    // points inside the (convex) map, no unknown voxel farther out is nearer than the shell.
    for (int z = -1; z <= 24; ++z) {
      for (int y = -1; y <= 24; ++y) {
        for (int x = -1; x <= 48; ++x) {
          const EsdfVoxel* v = esdf.FindVoxel({x, y, z});
          const VoxelState s = v ? v->state : VoxelState::kUnknown;
          if (s == VoxelState::kOccupied) obstacles[0].push_back(grid.Center({x, y, z}));
          if (s != VoxelState::kFree) obstacles[1].push_back(grid.Center({x, y, z}));
        }
      }
    }
  }

  const std::vector<Vector3d>& Obstacles(UnknownSpace policy) const {
    return obstacles[policy == UnknownSpace::kOptimistic ? 0 : 1];
  }
  // Distance from p (inside the map) to the nearest obstacle voxel centre.
  double Clearance(const Vector3d& p, UnknownSpace policy) const {
    double best = std::numeric_limits<double>::infinity();
    for (const Vector3d& q : Obstacles(policy)) best = std::min(best, (q - p).norm());
    return best;
  }

  TsdfLayer tsdf;
  EsdfLayer esdf;
  std::vector<Vector3d> obstacles[2];  // optimistic, conservative
};

constexpr UnknownSpace kPolicies[] = {UnknownSpace::kOptimistic, UnknownSpace::kConservative};

TEST(QueriesSphereTest, WallWithKnownClearance) {
  const WallMap map(false);
  const double h = HalfDiagonal(map.esdf.grid());
  // A voxel centre 2 m in front of the wall's first occupied centres (x = 4.9); the unknown
  // space around the map is 2.5 m away or more, so both policies see a clearance of 2 m.
  const Vector3d p(2.9, 2.5, 2.5);
  for (const UnknownSpace policy : kPolicies) {
    EXPECT_NEAR(map.Clearance(p, policy), 2.0, 1e-9);
    // Accepted with twice the half-diagonal to spare, refused when the wall is inside.
    EXPECT_TRUE(IsSphereTraversable(map.esdf, p, 2.0 - 2.0 * h - 1e-6, policy));
    EXPECT_FALSE(IsSphereTraversable(map.esdf, p, 2.0 + 1e-6, policy));
    EXPECT_FALSE(IsSphereTraversable(map.esdf, {5.5, 2.4, 2.4}, 0.0, policy));  // in the wall
  }
  EXPECT_TRUE(IsSphereTraversable(map.esdf, p, 0.0, UnknownSpace::kOptimistic));
}

TEST(QueriesSphereTest, UnknownSpaceBlocksOnlyConservativeChecks) {
  const WallMap map(true);
  const double h = HalfDiagonal(map.esdf.grid());
  // The unknown slab starts at y index 20 (centre 4.1 m), 1.6 m from p; the wall is 2 m away.
  const Vector3d p(2.9, 2.5, 2.5);
  EXPECT_NEAR(map.Clearance(p, UnknownSpace::kOptimistic), 2.0, 1e-9);
  EXPECT_NEAR(map.Clearance(p, UnknownSpace::kConservative), 1.6, 1e-9);
  const double radius = 1.7 - h;
  EXPECT_TRUE(IsSphereTraversable(map.esdf, p, radius, UnknownSpace::kOptimistic));
  EXPECT_FALSE(IsSphereTraversable(map.esdf, p, radius, UnknownSpace::kConservative));
  EXPECT_TRUE(IsSphereTraversable(map.esdf, p, 1.6 - 2.0 * h - 1e-6, UnknownSpace::kConservative));
  // Inside the unknown slab.
  EXPECT_TRUE(IsSphereTraversable(map.esdf, {2.9, 4.5, 2.4}, 0.1, UnknownSpace::kOptimistic));
  EXPECT_FALSE(IsSphereTraversable(map.esdf, {2.9, 4.5, 2.4}, 0.0, UnknownSpace::kConservative));
}

TEST(QueriesSphereTest, OutsideAllocatedBlocksOnlyOptimisticPasses) {
  const WallMap map(false);
  // Just outside the map's -x face, and far away: no ESDF value, so the rule decides.
  for (const Vector3d& p : {Vector3d(-0.1, 2.4, 2.4), Vector3d(50.0, -20.0, 3.0)}) {
    EXPECT_TRUE(IsSphereTraversable(map.esdf, p, 0.5, UnknownSpace::kOptimistic));
    EXPECT_FALSE(IsSphereTraversable(map.esdf, p, 0.5, UnknownSpace::kConservative));
  }
  // Even right beside the wall's end (x = 4.9..9.6 at y < 0).
  EXPECT_TRUE(IsSphereTraversable(map.esdf, {6.0, -0.1, 2.4}, 1.0, UnknownSpace::kOptimistic));
}

TEST(QueriesSphereTest, AcceptedSpheresHoldNoObstacleCentre) {
  const WallMap map(true);
  Rng rng(41, "queries_spheres");
  int accepted[2] = {0, 0};
  for (int i = 0; i < 300; ++i) {
    const Vector3d p(rng.Uniform(0.0, 9.6), rng.Uniform(0.0, 4.8), rng.Uniform(0.0, 4.8));
    const double radius = rng.Uniform(0.0, 1.2);
    for (int k = 0; k < 2; ++k) {
      if (!IsSphereTraversable(map.esdf, p, radius, kPolicies[k])) continue;
      ++accepted[k];
      ASSERT_GE(map.Clearance(p, kPolicies[k]), radius) << p.transpose() << " r " << radius;
    }
  }
  EXPECT_GT(accepted[0], 30);
  EXPECT_GT(accepted[1], 10);
}

// Distance from q to the segment a-b.
double SegmentDistance(const Vector3d& a, const Vector3d& b, const Vector3d& q) {
  const Vector3d ab = b - a;
  const double t =
      ab.squaredNorm() > 0.0 ? std::clamp((q - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
  return (a + t * ab - q).norm();
}

TEST(QueriesSegmentTest, WallWithKnownClearance) {
  const WallMap map(true);
  const double h = HalfDiagonal(map.esdf.grid());
  const double s = 0.1;  // sample spacing bound: voxel / 2
  // Parallel to the wall at 2 m (x = 2.9), in known space along y in [0.5, 3.5]; the unknown
  // slab beyond b and the unknown shell before a are 0.608 m away (0.6 in y, 0.1 in z).
  const Vector3d a(2.9, 0.5, 2.4);
  const Vector3d b(2.9, 3.5, 2.4);
  EXPECT_NEAR(std::min(map.Clearance(a, UnknownSpace::kConservative),
                       map.Clearance(b, UnknownSpace::kConservative)),
              std::sqrt(0.37), 1e-9);
  EXPECT_TRUE(IsSegmentTraversable(map.esdf, a, b, 0.6 - 2.0 * h - s / 2 - 1e-6,
                                   UnknownSpace::kConservative));
  EXPECT_FALSE(IsSegmentTraversable(map.esdf, a, b, 0.61, UnknownSpace::kConservative));
  EXPECT_TRUE(IsSegmentTraversable(map.esdf, a, b, 1.5, UnknownSpace::kOptimistic));
  // Towards the wall, ending 0.52 m before its nearest centres.
  EXPECT_TRUE(IsSegmentTraversable(map.esdf, {1.0, 2.4, 2.4}, {4.4, 2.4, 2.4}, 0.1,
                                   UnknownSpace::kOptimistic));
  EXPECT_FALSE(IsSegmentTraversable(map.esdf, {1.0, 2.4, 2.4}, {4.4, 2.4, 2.4}, 0.6,
                                    UnknownSpace::kOptimistic));
  // Through the wall: refused whatever the radius.
  EXPECT_FALSE(IsSegmentTraversable(map.esdf, {3.0, 2.4, 2.4}, {7.0, 2.4, 2.4}, 0.0,
                                    UnknownSpace::kOptimistic));
  // Into the unknown slab and out of the map.
  EXPECT_FALSE(IsSegmentTraversable(map.esdf, {2.9, 2.0, 2.4}, {2.9, 4.6, 2.4}, 0.0,
                                    UnknownSpace::kConservative));
  EXPECT_TRUE(IsSegmentTraversable(map.esdf, {2.9, 2.0, 2.4}, {2.9, 4.6, 2.4}, 0.1,
                                   UnknownSpace::kOptimistic));
  EXPECT_FALSE(IsSegmentTraversable(map.esdf, {1.0, 2.4, 2.4}, {-2.0, 2.4, 2.4}, 0.0,
                                    UnknownSpace::kConservative));
  // Within one voxel (value 2 m, optimistic) a 0.08 m segment has one interval, so both ends
  // are checked at radius + 0.04 m: a radius whose sphere passes can still fail as a segment.
  const Vector3d c(2.86, 2.5, 2.5);
  const Vector3d d(2.94, 2.5, 2.5);
  ASSERT_EQ(map.esdf.grid().VoxelOf(c), map.esdf.grid().VoxelOf(d));
  EXPECT_TRUE(IsSphereTraversable(map.esdf, c, 2.0 - h - 0.03, UnknownSpace::kOptimistic));
  EXPECT_FALSE(IsSegmentTraversable(map.esdf, c, d, 2.0 - h - 0.03, UnknownSpace::kOptimistic));
  EXPECT_TRUE(IsSegmentTraversable(map.esdf, c, d, 2.0 - h - 0.06, UnknownSpace::kOptimistic));
  // A point segment is a sphere.
  EXPECT_EQ(IsSegmentTraversable(map.esdf, a, a, 1.0, UnknownSpace::kOptimistic),
            IsSphereTraversable(map.esdf, a, 1.0, UnknownSpace::kOptimistic));
}

TEST(QueriesSegmentTest, AcceptedSegmentsKeepTheirCapsuleClear) {
  const WallMap map(true);
  Rng rng(43, "queries_segments");
  const Grid& grid = map.esdf.grid();
  int accepted[2] = {0, 0};
  for (int i = 0; i < 300; ++i) {
    const Vector3d a(rng.Uniform(0.0, 9.6), rng.Uniform(0.0, 4.8), rng.Uniform(0.0, 4.8));
    const Vector3d b = a + RandomPoint(rng, 1.5);
    const double radius = rng.Uniform(0.0, 1.0);
    for (int k = 0; k < 2; ++k) {
      if (!IsSegmentTraversable(map.esdf, a, b, radius, kPolicies[k])) continue;
      // Optimistic checks pass outside the map without looking; only judge inside segments.
      if (k == 0 && (map.esdf.FindVoxel(grid.VoxelOf(a)) == nullptr ||
                     map.esdf.FindVoxel(grid.VoxelOf(b)) == nullptr)) {
        continue;
      }
      ++accepted[k];
      for (const Vector3d& q : map.Obstacles(kPolicies[k])) {
        ASSERT_GE(SegmentDistance(a, b, q), radius) << a.transpose() << " -> " << b.transpose();
      }
    }
  }
  EXPECT_GT(accepted[0], 30);
  EXPECT_GT(accepted[1], 10);
}

TEST(QueriesFirstHitTest, FindsTheFirstObstacleAlongTheRay) {
  const WallMap map(true);
  // Along +x into the wall: its first occupied voxel.
  EXPECT_EQ(FirstHit(map.esdf, {1.0, 2.5, 2.5}, {8.0, 2.5, 2.5}, UnknownSpace::kOptimistic),
            VoxelIndex(24, 12, 12));
  EXPECT_FALSE(FirstHit(map.esdf, {1.0, 2.5, 2.5}, {4.7, 2.5, 2.5}, UnknownSpace::kOptimistic));
  // Along +y into the unknown slab: only the conservative policy stops there.
  EXPECT_EQ(FirstHit(map.esdf, {2.9, 1.0, 2.5}, {2.9, 4.7, 2.5}, UnknownSpace::kConservative),
            VoxelIndex(14, 20, 12));
  EXPECT_FALSE(FirstHit(map.esdf, {2.9, 1.0, 2.5}, {2.9, 4.7, 2.5}, UnknownSpace::kOptimistic));
  // Leaving the map: the first voxel outside counts as unknown.
  EXPECT_EQ(FirstHit(map.esdf, {1.0, 2.5, 2.5}, {1.0, 2.5, -1.0}, UnknownSpace::kConservative),
            VoxelIndex(5, 12, -1));
}

}  // namespace
}  // namespace glocal::voxel
