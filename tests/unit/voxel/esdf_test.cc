#include "glocal/voxel/esdf.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "glocal/common/random.h"

namespace glocal::voxel {
namespace {

constexpr double kToleranceMetres = 1e-5;

TsdfVoxel Observed(double distance_m) {
  TsdfVoxel v;
  v.observations = 1;
  v.weight = kWeightScale;
  v.weighted_distance = std::llround(distance_m * kDistanceScale) * int64_t{kWeightScale};
  return v;
}

void SetVoxel(TsdfLayer& layer, const VoxelIndex& v, const TsdfVoxel& value) {
  const Grid& grid = layer.grid();
  TsdfBlock& block = layer.Allocate(grid.BlockOf(v));
  TsdfVoxel& slot = block.at(grid.Linear(grid.LocalOf(v)));
  block.used += static_cast<int32_t>(value.observed()) - static_cast<int32_t>(slot.observed());
  slot = value;
}

LayerConfig MakeLayerConfig(double voxel_size_m, int32_t voxels_per_side) {
  LayerConfig c;
  c.voxel_size_m = voxel_size_m;
  c.voxels_per_side = voxels_per_side;
  return c;
}

// Fills the given blocks with random voxels: occupied, free or left unknown.
void FillRandom(TsdfLayer& layer, const std::vector<BlockIndex>& blocks, double p_occupied,
                double p_unknown, Rng& rng) {
  const Grid& grid = layer.grid();
  for (const BlockIndex& b : blocks) {
    layer.Allocate(b);
    for (int32_t i = 0; i < grid.voxels_per_block(); ++i) {
      const VoxelIndex v = grid.GlobalOf(b, grid.Unlinear(i));
      const double u = rng.Uniform();
      if (u < p_occupied) {
        SetVoxel(layer, v, Observed(rng.Uniform(-0.6, 0.1)));
      } else if (u < p_occupied + p_unknown) {
        continue;
      } else {
        SetVoxel(layer, v, Observed(rng.Uniform(0.11, 0.6)));
      }
    }
  }
}

VoxelState StateIn(const TsdfLayer& layer, const VoxelIndex& v, const EsdfConfig& config) {
  const TsdfVoxel* voxel = layer.FindVoxel(v);
  return voxel ? StateOf(*voxel, static_cast<float>(config.occupied_distance_m))
               : VoxelState::kUnknown;
}

double Clamp(int64_t squared_voxels, const Grid& grid, const EsdfConfig& config) {
  return std::min(std::sqrt(static_cast<double>(squared_voxels)) * grid.voxel_size(),
                  config.max_distance_m);
}

// Every global voxel index of the layer's blocks, IndexLess block order.
std::vector<VoxelIndex> AllVoxels(const TsdfLayer& layer) {
  std::vector<VoxelIndex> out;
  const Grid& grid = layer.grid();
  for (const BlockIndex& b : layer.SortedBlocks()) {
    for (int32_t i = 0; i < grid.voxels_per_block(); ++i) {
      out.push_back(grid.GlobalOf(b, grid.Unlinear(i)));
    }
  }
  return out;
}

// Optimistic reference: the nearest of all occupied voxel centres, by exhaustive search.
std::vector<double> BruteForceOptimistic(const TsdfLayer& layer, const EsdfConfig& config) {
  std::vector<VoxelIndex> occupied;
  for (const VoxelIndex& v : AllVoxels(layer)) {
    if (StateIn(layer, v, config) == VoxelState::kOccupied) occupied.push_back(v);
  }
  std::vector<double> out;
  for (const VoxelIndex& v : AllVoxels(layer)) {
    int64_t best = std::numeric_limits<int64_t>::max();
    for (const VoxelIndex& q : occupied) best = std::min<int64_t>(best, (v - q).squaredNorm());
    out.push_back(best == std::numeric_limits<int64_t>::max() ? config.max_distance_m
                                                              : Clamp(best, layer.grid(), config));
  }
  return out;
}

// Conservative reference: the nearest occupied or unknown voxel (also outside blocks), searched
// over every voxel of the cube of half-edge ceil(max distance) around each voxel; anything
// outside that cube is farther than the max distance.
std::vector<double> BruteForceConservative(const TsdfLayer& layer, const EsdfConfig& config) {
  const Grid& grid = layer.grid();
  const int32_t reach = static_cast<int32_t>(std::ceil(config.max_distance_m / grid.voxel_size()));
  const int32_t vps = grid.voxels_per_side();
  const int32_t edge = vps + 2 * reach;
  std::vector<double> out;
  std::vector<uint8_t> obstacle(static_cast<size_t>(edge) * edge * edge);
  for (const BlockIndex& b : layer.SortedBlocks()) {
    // Obstacle flags of the block's neighbourhood, so the cube searches need no hash lookups.
    const VoxelIndex origin = b * vps - VoxelIndex::Constant(reach);
    for (int32_t z = 0; z < edge; ++z) {
      for (int32_t y = 0; y < edge; ++y) {
        for (int32_t x = 0; x < edge; ++x) {
          obstacle[x + edge * (y + edge * z)] =
              StateIn(layer, origin + VoxelIndex(x, y, z), config) != VoxelState::kFree;
        }
      }
    }
    for (int32_t i = 0; i < grid.voxels_per_block(); ++i) {
      const VoxelIndex local = grid.Unlinear(i) + VoxelIndex::Constant(reach);
      int64_t best = std::numeric_limits<int64_t>::max();
      for (int32_t z = local.z() - reach; z <= local.z() + reach; ++z) {
        const int64_t dz2 = int64_t{z - local.z()} * (z - local.z());
        if (dz2 >= best) continue;
        for (int32_t y = local.y() - reach; y <= local.y() + reach; ++y) {
          const int64_t dyz2 = dz2 + int64_t{y - local.y()} * (y - local.y());
          if (dyz2 >= best) continue;
          for (int32_t x = local.x() - reach; x <= local.x() + reach; ++x) {
            if (obstacle[x + edge * (y + edge * z)]) {
              best = std::min(best, dyz2 + int64_t{x - local.x()} * (x - local.x()));
            }
          }
        }
      }
      out.push_back(best == std::numeric_limits<int64_t>::max() ? config.max_distance_m
                                                                : Clamp(best, grid, config));
    }
  }
  return out;
}

// Compares states and both fields with the references; returns a description of the first
// mismatches and their count.
std::string Compare(const TsdfLayer& tsdf, const EsdfLayer& esdf, const EsdfConfig& config,
                    int* mismatches) {
  const std::vector<VoxelIndex> voxels = AllVoxels(tsdf);
  const std::vector<double> optimistic = BruteForceOptimistic(tsdf, config);
  const std::vector<double> conservative =
      config.conservative ? BruteForceConservative(tsdf, config) : std::vector<double>();
  std::ostringstream report;
  *mismatches = 0;
  for (size_t i = 0; i < voxels.size(); ++i) {
    const EsdfVoxel* e = esdf.FindVoxel(voxels[i]);
    if (e == nullptr) {
      if ((*mismatches)++ < 5) report << "no ESDF voxel at " << voxels[i].transpose() << "\n";
      continue;
    }
    const double expected_conservative = config.conservative ? conservative[i] : 0.0;
    const bool ok =
        e->state == StateIn(tsdf, voxels[i], config) &&
        std::abs(e->distance_m - optimistic[i]) <= kToleranceMetres &&
        std::abs(e->conservative_distance_m - expected_conservative) <= kToleranceMetres;
    if (!ok && (*mismatches)++ < 5) {
      report << "voxel " << voxels[i].transpose() << ": distance " << e->distance_m << " vs "
             << optimistic[i] << ", conservative " << e->conservative_distance_m << " vs "
             << expected_conservative << ", state " << static_cast<int>(e->state) << "\n";
    }
  }
  return report.str();
}

void ExpectMatchesBruteForce(const TsdfLayer& tsdf, const EsdfLayer& esdf,
                             const EsdfConfig& config) {
  ASSERT_EQ(esdf.num_blocks(), tsdf.num_blocks());
  int mismatches = 0;
  const std::string report = Compare(tsdf, esdf, config, &mismatches);
  EXPECT_EQ(mismatches, 0) << report;
}

int CountVoxels(const EsdfLayer& esdf, bool (*predicate)(const EsdfVoxel&)) {
  int n = 0;
  esdf.ForEachBlock([&](const EsdfBlock& b) {
    for (const EsdfVoxel& v : b.voxels()) n += predicate(v);
  });
  return n;
}

TEST(EsdfConfigTest, DefaultsAreValid) { EXPECT_TRUE(ValidateConfig(EsdfConfig()).ok()); }

TEST(EsdfConfigTest, RejectsShortMaxDistanceAndNamesTheField) {
  EsdfConfig config;
  config.max_distance_m = 2.0;
  const ConfigErrors errors = ValidateConfig(config, "esdf");
  ASSERT_EQ(errors.errors().size(), 1u);
  EXPECT_EQ(errors.errors()[0].path, "esdf.max_distance_m");
  EXPECT_NE(errors.errors()[0].message.find("2.5"), std::string::npos);
}

TEST(EsdfConfigTest, RejectsZeroThreadsAndNamesTheField) {
  EsdfConfig config;
  config.threads = 0;
  const std::string text = ValidateConfig(config, "esdf").ToString();
  EXPECT_NE(text.find("esdf.threads"), std::string::npos) << text;
}

TEST(EsdfConfigTest, RejectsNonFiniteOccupiedDistance) {
  EsdfConfig config;
  config.occupied_distance_m = std::numeric_limits<double>::quiet_NaN();
  const ConfigErrors errors = ValidateConfig(config);
  ASSERT_EQ(errors.errors().size(), 1u);
  EXPECT_EQ(errors.errors()[0].path, "occupied_distance_m");
}

TEST(EsdfConfigDeathTest, InvalidConfigAborts) {
  EsdfConfig config;
  config.max_distance_m = 1.0;
  EXPECT_DEATH(EsdfIntegrator integrator(config), "max_distance_m");
}

TEST(EsdfDeathTest, MismatchedGridsAbort) {
  TsdfLayer tsdf(MakeLayerConfig(0.2, 8));
  EsdfLayer esdf(MakeLayerConfig(0.1, 8));
  EsdfIntegrator integrator{EsdfConfig()};
  EXPECT_DEATH(integrator.Update(tsdf, esdf), "different grids");
}

TEST(EsdfTest, OptimisticMatchesBruteForceOnRandomVoxels) {
  TsdfLayer tsdf(MakeLayerConfig(0.2, 8));
  Rng rng(7, "esdf_random");
  // Adjacent blocks, a diagonal neighbour and one across a one-block gap.
  FillRandom(tsdf, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 1}, {3, 0, 0}}, 0.02, 0.3, rng);
  EsdfConfig config;
  config.max_distance_m = 2.5;
  config.conservative = false;
  EsdfLayer esdf(tsdf.config());
  const EsdfUpdate update = EsdfIntegrator(config).Update(tsdf, esdf);
  EXPECT_EQ(update.voxels, 5u * 512u);
  EXPECT_EQ(update.changed, tsdf.SortedBlocks());
  ExpectMatchesBruteForce(tsdf, esdf, config);
  // Not computed without the conservative flag: documented as 0.
  EXPECT_EQ(CountVoxels(esdf, [](const EsdfVoxel& v) { return v.conservative_distance_m != 0; }),
            0);
  // The test means something: the layer has both zero and positive unclamped distances.
  EXPECT_GT(CountVoxels(esdf, [](const EsdfVoxel& v) { return v.distance_m == 0.0f; }), 0);
  EXPECT_GT(
      CountVoxels(esdf,
                  [](const EsdfVoxel& v) { return v.distance_m > 0.3f && v.distance_m < 2.0f; }),
      100);
}

TEST(EsdfTest, ConservativeMatchesBruteForceWithUnknownVoxels) {
  TsdfLayer tsdf(MakeLayerConfig(0.25, 8));
  Rng rng(11, "esdf_conservative");
  // Mostly free with sparse unknown voxels, so conservative distances are not all tiny.
  FillRandom(tsdf, {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, 1, 1}}, 0.004, 0.004,
             rng);
  EsdfConfig config;
  config.max_distance_m = 2.5;
  EsdfLayer esdf(tsdf.config());
  EsdfIntegrator(config).Update(tsdf, esdf);
  ExpectMatchesBruteForce(tsdf, esdf, config);
  // Unknown voxels are obstacles for the conservative field only.
  EXPECT_GT(CountVoxels(esdf,
                        [](const EsdfVoxel& v) {
                          return v.state == VoxelState::kUnknown && v.distance_m > 0.0f &&
                                 v.conservative_distance_m == 0.0f;
                        }),
            0);
  EXPECT_GT(CountVoxels(esdf,
                        [](const EsdfVoxel& v) {
                          return v.conservative_distance_m > 0.6f &&
                                 v.conservative_distance_m < v.distance_m;
                        }),
            0);
}

TEST(EsdfTest, ClampsAtMaxDistance) {
  for (const double voxel_size : {0.2, 0.3}) {
    TsdfLayer tsdf(MakeLayerConfig(voxel_size, 8));
    const Grid& grid = tsdf.grid();
    // A fully observed free cube of 3^3 blocks with one occupied voxel near a corner.
    for (int32_t z = 0; z < 3; ++z) {
      for (int32_t y = 0; y < 3; ++y) {
        for (int32_t x = 0; x < 3; ++x) {
          for (int32_t i = 0; i < grid.voxels_per_block(); ++i) {
            SetVoxel(tsdf, grid.GlobalOf({x, y, z}, grid.Unlinear(i)), Observed(0.6));
          }
        }
      }
    }
    const VoxelIndex obstacle(3, 4, 5);
    SetVoxel(tsdf, obstacle, Observed(0.0));
    EsdfConfig config;
    config.max_distance_m = 2.5;
    EsdfLayer esdf(tsdf.config());
    EsdfIntegrator(config).Update(tsdf, esdf);
    int clamped = 0;
    int exact = 0;
    for (const VoxelIndex& v : AllVoxels(tsdf)) {
      const double truth =
          std::sqrt(static_cast<double>((v - obstacle).squaredNorm())) * voxel_size;
      const float d = esdf.FindVoxel(v)->distance_m;
      if (truth > config.max_distance_m) {
        // Clamped values are exactly the max distance, not merely close to it.
        ASSERT_EQ(d, static_cast<float>(config.max_distance_m)) << v.transpose();
        ++clamped;
      } else {
        ASSERT_NEAR(d, truth, kToleranceMetres) << v.transpose();
        ++exact;
      }
    }
    EXPECT_GT(clamped, 1000);
    EXPECT_GT(exact, 100);
    ExpectMatchesBruteForce(tsdf, esdf, config);
  }
}

TEST(EsdfTest, PlaneDistancesEqualOffsetToTheOccupiedLayer) {
  TsdfLayer tsdf(MakeLayerConfig(0.2, 8));
  const Grid& grid = tsdf.grid();
  // A floor at z = 1.3 m: the TSDF is the truncated height above it, observed everywhere, so
  // the occupied layer tops out at voxel z = 6 (centre 1.3 m, distance 0 <= 0.1).
  const double floor_z = 1.3;
  for (int32_t bz = 0; bz < 3; ++bz) {
    for (int32_t by = -1; by < 2; ++by) {
      for (int32_t bx = -1; bx < 2; ++bx) {
        for (int32_t i = 0; i < grid.voxels_per_block(); ++i) {
          const VoxelIndex v = grid.GlobalOf({bx, by, bz}, grid.Unlinear(i));
          const double d = std::clamp(grid.Center(v).z() - floor_z, -0.6, 0.6);
          SetVoxel(tsdf, v, Observed(d));
        }
      }
    }
  }
  EsdfConfig config;
  config.max_distance_m = 2.5;
  EsdfLayer esdf(tsdf.config());
  EsdfIntegrator(config).Update(tsdf, esdf);
  for (const VoxelIndex& v : AllVoxels(tsdf)) {
    const EsdfVoxel& e = *esdf.FindVoxel(v);
    const double offset = std::max(0, v.z() - 6) * grid.voxel_size();
    ASSERT_NEAR(e.distance_m, std::min(offset, config.max_distance_m), kToleranceMetres)
        << v.transpose();
    ASSERT_EQ(e.state, v.z() <= 6 ? VoxelState::kOccupied : VoxelState::kFree);
  }
  // Low above the middle of the floor, the unknown space around the blocks (12 or more voxels
  // away) is farther than the floor (3 voxels).
  const VoxelIndex low(4, 4, 9);
  EXPECT_NEAR(esdf.FindVoxel(low)->conservative_distance_m, 0.6, kToleranceMetres);
  ExpectMatchesBruteForce(tsdf, esdf, config);
}

TEST(EsdfTest, SecondUpdateWithoutChangeReportsNothing) {
  TsdfLayer tsdf(MakeLayerConfig(0.2, 8));
  Rng rng(3, "esdf_twice");
  FillRandom(tsdf, {{0, 0, 0}, {1, 0, 0}, {0, 0, 1}}, 0.01, 0.2, rng);
  EsdfLayer esdf(tsdf.config());
  const EsdfIntegrator integrator{EsdfConfig()};
  const EsdfUpdate first = integrator.Update(tsdf, esdf);
  EXPECT_EQ(first.changed, tsdf.SortedBlocks());
  EXPECT_TRUE(first.removed.empty());
  const EsdfLayer before = esdf;
  const EsdfUpdate second = integrator.Update(tsdf, esdf);
  EXPECT_TRUE(second.changed.empty());
  EXPECT_TRUE(second.removed.empty());
  EXPECT_EQ(second.voxels, first.voxels);
  for (const BlockIndex& b : tsdf.SortedBlocks()) {
    EXPECT_EQ(esdf.Find(b)->voxels(), before.Find(b)->voxels());
  }
}

TEST(EsdfTest, ThreadCountDoesNotChangeTheResult) {
  TsdfLayer tsdf(MakeLayerConfig(0.2, 8));
  Rng rng(5, "esdf_threads");
  std::vector<BlockIndex> blocks;
  for (int32_t z = 0; z < 2; ++z) {
    for (int32_t y = 0; y < 3; ++y) {
      for (int32_t x = 0; x < 4; ++x) blocks.emplace_back(x, y, z);
    }
  }
  blocks.emplace_back(40, -7, 3);  // a second cluster
  FillRandom(tsdf, blocks, 0.01, 0.05, rng);
  EsdfConfig one;
  one.threads = 1;
  EsdfConfig three = one;
  three.threads = 3;
  EsdfLayer a(tsdf.config()), b(tsdf.config());
  EXPECT_EQ(EsdfIntegrator(one).Update(tsdf, a).changed,
            EsdfIntegrator(three).Update(tsdf, b).changed);
  // A second update over the existing fields: the same blocks are found changed.
  FillRandom(tsdf, {{1, 1, 0}, {3, 2, 1}}, 0.05, 0.05, rng);
  const EsdfUpdate second_a = EsdfIntegrator(one).Update(tsdf, a);
  const EsdfUpdate second_b = EsdfIntegrator(three).Update(tsdf, b);
  EXPECT_EQ(second_a.changed, second_b.changed);
  EXPECT_FALSE(second_a.changed.empty());
  EXPECT_LT(second_a.changed.size(), blocks.size());
  ASSERT_EQ(a.SortedBlocks(), b.SortedBlocks());
  for (const BlockIndex& block : a.SortedBlocks()) {
    EXPECT_EQ(a.Find(block)->voxels(), b.Find(block)->voxels());
    EXPECT_EQ(a.Find(block)->used, b.Find(block)->used);
  }
  ExpectMatchesBruteForce(tsdf, b, three);
}

TEST(EsdfTest, ChangedListsExactlyTheBlocksThatChanged) {
  TsdfLayer tsdf(MakeLayerConfig(0.2, 8));
  const Grid& grid = tsdf.grid();
  // A free row of 6 blocks (9.6 m) plus a block far away; all observed free.
  const std::vector<BlockIndex> blocks = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0},  {3, 0, 0},
                                          {4, 0, 0}, {5, 0, 0}, {20, 5, -3}};
  for (const BlockIndex& b : blocks) {
    for (int32_t i = 0; i < grid.voxels_per_block(); ++i) {
      SetVoxel(tsdf, grid.GlobalOf(b, grid.Unlinear(i)), Observed(0.6));
    }
  }
  EsdfLayer esdf(tsdf.config());
  EsdfConfig config;
  config.max_distance_m = 2.5;
  const EsdfIntegrator integrator(config);
  (void)integrator.Update(tsdf, esdf);
  const EsdfLayer before = esdf;

  // An obstacle at x = 7 changes distances up to 2.5 m = 12.5 voxels away: blocks 0-2 only
  // (block 3 starts 17 voxels away).
  SetVoxel(tsdf, {7, 3, 4}, Observed(0.0));
  const EsdfUpdate update = integrator.Update(tsdf, esdf);
  std::vector<BlockIndex> expected;
  for (const BlockIndex& b : esdf.SortedBlocks()) {
    if (esdf.Find(b)->voxels() != before.Find(b)->voxels()) expected.push_back(b);
  }
  EXPECT_EQ(update.changed, expected);
  EXPECT_EQ(update.changed, (std::vector<BlockIndex>{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}));
  EXPECT_TRUE(update.removed.empty());
  ExpectMatchesBruteForce(tsdf, esdf, config);
}

TEST(EsdfTest, RemovedTsdfBlocksDisappearFromTheEsdf) {
  TsdfLayer tsdf(MakeLayerConfig(0.2, 8));
  Rng rng(5, "esdf_removed");
  FillRandom(tsdf, {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {-4, 0, 0}}, 0.02, 0.2, rng);
  EsdfLayer esdf(tsdf.config());
  EsdfConfig config;
  config.max_distance_m = 2.5;
  const EsdfIntegrator integrator(config);
  (void)integrator.Update(tsdf, esdf);
  const EsdfLayer before = esdf;

  ASSERT_TRUE(tsdf.Remove({2, 0, 0}));
  ASSERT_TRUE(tsdf.Remove({-4, 0, 0}));
  const EsdfUpdate update = integrator.Update(tsdf, esdf);
  EXPECT_EQ(update.removed, (std::vector<BlockIndex>{{-4, 0, 0}, {2, 0, 0}}));
  EXPECT_EQ(esdf.SortedBlocks(), tsdf.SortedBlocks());
  EXPECT_EQ(esdf.Find({2, 0, 0}), nullptr);
  // Its obstacles no longer count for the others; for the conservative field the gone block
  // became unknown, an obstacle. Block 1 borders it, so it changed; every change is reported.
  std::vector<BlockIndex> expected;
  for (const BlockIndex& b : esdf.SortedBlocks()) {
    if (esdf.Find(b)->voxels() != before.Find(b)->voxels()) expected.push_back(b);
  }
  EXPECT_EQ(update.changed, expected);
  EXPECT_NE(std::find(expected.begin(), expected.end(), BlockIndex(1, 0, 0)), expected.end());
  ExpectMatchesBruteForce(tsdf, esdf, config);

  // An ESDF block that never had a TSDF block is removed too.
  esdf.Allocate({9, 9, 9});
  const EsdfUpdate again = integrator.Update(tsdf, esdf);
  EXPECT_EQ(again.removed, (std::vector<BlockIndex>{{9, 9, 9}}));
  EXPECT_TRUE(again.changed.empty());

  tsdf.Clear();
  const EsdfUpdate emptied = integrator.Update(tsdf, esdf);
  EXPECT_EQ(emptied.removed, (std::vector<BlockIndex>{{0, 0, 0}, {1, 0, 0}}));
  EXPECT_TRUE(esdf.empty());
  EXPECT_EQ(emptied.voxels, 0u);
}

TEST(EsdfTest, NegativeBlockCoordinatesMatchBruteForce) {
  TsdfLayer tsdf(MakeLayerConfig(0.2, 8));
  Rng rng(13, "esdf_negative");
  FillRandom(tsdf, {{-1, -1, -1}, {-1, 0, -1}, {0, -1, 0}, {-2, -1, -1}, {0, 0, 0}, {-1, -1, -3}},
             0.01, 0.1, rng);
  EsdfConfig config;
  config.max_distance_m = 2.5;
  EsdfLayer esdf(tsdf.config());
  EsdfIntegrator(config).Update(tsdf, esdf);
  ExpectMatchesBruteForce(tsdf, esdf, config);
}

TEST(EsdfTest, FarApartBlocksMatchBruteForce) {
  // Separate clusters, one across negative coordinates; a dense box over all of them would
  // have ~10^8 voxels.
  TsdfLayer tsdf(MakeLayerConfig(0.25, 4));
  Rng rng(17, "esdf_far");
  FillRandom(tsdf,
             {{0, 0, 0}, {1, 0, 0}, {3, 0, 0}, {120, -90, 60}, {121, -90, 60}, {-100, 100, -100}},
             0.03, 0.05, rng);
  EsdfConfig config;
  config.max_distance_m = 2.5;
  EsdfLayer esdf(tsdf.config());
  EsdfIntegrator(config).Update(tsdf, esdf);
  ExpectMatchesBruteForce(tsdf, esdf, config);
}

TEST(EsdfTest, ObstaclesAcrossAGapReachOtherBlocks) {
  // Two observed free blocks with unallocated blocks between them and one obstacle on the near
  // face of the far block, as far away as still counts (2.25 m of 2.5 m, and 1.8 m).
  struct Case {
    double voxel_size;
    int32_t voxels_per_side;
    BlockIndex far_block;
    VoxelIndex obstacle;
    VoxelIndex probe;
    double expected_m;
  };
  for (const Case& c : {Case{0.25, 4, {3, 0, 0}, {12, 1, 1}, {3, 1, 1}, 2.25},
                        Case{0.2, 8, {2, 0, 0}, {16, 4, 4}, {7, 4, 4}, 1.8}}) {
    TsdfLayer tsdf(MakeLayerConfig(c.voxel_size, c.voxels_per_side));
    const Grid& grid = tsdf.grid();
    for (const BlockIndex& b : {BlockIndex(0, 0, 0), c.far_block}) {
      for (int32_t i = 0; i < grid.voxels_per_block(); ++i) {
        SetVoxel(tsdf, grid.GlobalOf(b, grid.Unlinear(i)), Observed(0.6));
      }
    }
    SetVoxel(tsdf, c.obstacle, Observed(0.0));
    EsdfConfig config;
    config.max_distance_m = 2.5;
    EsdfLayer esdf(tsdf.config());
    EsdfIntegrator(config).Update(tsdf, esdf);
    EXPECT_NEAR(esdf.FindVoxel(c.probe)->distance_m, c.expected_m, kToleranceMetres);
    ExpectMatchesBruteForce(tsdf, esdf, config);
  }
}

TEST(EsdfTest, LargerMaxDistanceMatchesBruteForce) {
  TsdfLayer tsdf(MakeLayerConfig(0.2, 4));
  Rng rng(19, "esdf_long");
  FillRandom(tsdf, {{0, 0, 0}, {5, 0, 0}, {0, 6, 0}, {2, 2, 2}}, 0.01, 0.05, rng);
  EsdfConfig config;
  config.max_distance_m = 4.1;
  EsdfLayer esdf(tsdf.config());
  EsdfIntegrator(config).Update(tsdf, esdf);
  ExpectMatchesBruteForce(tsdf, esdf, config);
}

TEST(EsdfTest, OccupiedThresholdFollowsTheConfig) {
  TsdfLayer tsdf(MakeLayerConfig(0.2, 8));
  SetVoxel(tsdf, {1, 1, 1}, Observed(0.25));
  SetVoxel(tsdf, {6, 1, 1}, Observed(0.35));
  EsdfConfig config;
  config.occupied_distance_m = 0.3;
  EsdfLayer esdf(tsdf.config());
  EsdfIntegrator(config).Update(tsdf, esdf);
  EXPECT_EQ(esdf.FindVoxel({1, 1, 1})->state, VoxelState::kOccupied);
  EXPECT_EQ(esdf.FindVoxel({6, 1, 1})->state, VoxelState::kFree);
  EXPECT_NEAR(esdf.FindVoxel({6, 1, 1})->distance_m, 1.0, kToleranceMetres);
  // Its neighbours are unknown.
  EXPECT_NEAR(esdf.FindVoxel({6, 1, 1})->conservative_distance_m, 0.2, kToleranceMetres);
  EXPECT_EQ(esdf.Find({0, 0, 0})->used, 2);
}

}  // namespace
}  // namespace glocal::voxel
