#include "glocal/planning/lidar_gain.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <numbers>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include "fake_map.h"
#include "glocal/planning/layer_map_query.h"
#include "glocal/voxel/queries.h"

namespace glocal::planning {
namespace {

using Eigen::Vector3d;
using test::FakeMap;
using voxel::VoxelState;

constexpr double kPi = std::numbers::pi;
constexpr double kFar = 60.0;  // beyond every ray of these tests

// One beam along the sensor's +x axis.
sensing::LidarConfig SingleBeam(double mount_pitch_down_deg) {
  sensing::LidarConfig lidar;
  lidar.num_beams = 1;
  lidar.points_per_revolution = 1;
  lidar.mount_pitch_down_deg = mount_pitch_down_deg;
  return lidar;
}

GainConfig OneYaw() {
  GainConfig config;
  config.num_yaws = 1;
  return config;
}

// The gain recomputed the plain way: the sensor pose as T_O_B * T_B_S, every selected beam of
// every yaw walked with CastRay, unknown voxels collected in a std::set per yaw.
ViewpointGain ReferenceGain(const sensing::LidarConfig& lidar_config, const GainConfig& config,
                            const MapQuery& map, const Vector3d& p_O, double yaw_hint) {
  const sensing::Lidar lidar(lidar_config);
  const double range = config.max_range_m > 0.0 ? config.max_range_m : lidar_config.max_range_m;
  ViewpointGain best;
  for (int k = 0; k < config.num_yaws; ++k) {
    const double yaw = WrapAngle(yaw_hint + 2.0 * kPi * k / config.num_yaws);
    const Transform T_O_B =
        Eigen::Translation3d(p_O) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
    const Transform T_O_S = T_O_B * lidar.T_B_S();
    std::set<std::tuple<int, int, int>> unknown;
    for (int column = 0; column < lidar_config.points_per_revolution;
         column += config.azimuth_stride) {
      for (int beam = 0; beam < lidar_config.num_beams; beam += config.beam_stride) {
        const Vector3d d_O =
            (T_O_S.linear() *
             lidar.directions_S()[column * lidar_config.num_beams + beam].cast<double>())
                .normalized();
        const Vector3d s_O = T_O_S.translation();
        voxel::CastRay(map.grid(), s_O, s_O + range * d_O, [&](const voxel::VoxelIndex& v) {
          const VoxelState state = map.GainState(v);
          if (state == VoxelState::kOccupied) return false;
          if (state == VoxelState::kUnknown) unknown.emplace(v.x(), v.y(), v.z());
          return true;
        });
      }
    }
    if (k == 0 || static_cast<double>(unknown.size()) > best.voxels) {
      best = {static_cast<double>(unknown.size()), yaw};
    }
  }
  return best;
}

// Everything within kFar observed, except the box hole (a union of the six boxes around it).
void ObserveAllBut(FakeMap& map, const Vector3d& lo, const Vector3d& hi) {
  const Vector3d far = Vector3d::Constant(kFar);
  for (int axis = 0; axis < 3; ++axis) {
    Vector3d below_hi = far;
    below_hi[axis] = lo[axis];
    Vector3d above_lo = -far;
    above_lo[axis] = hi[axis];
    map.AddObserved(-far, below_hi);
    map.AddObserved(above_lo, far);
  }
}

TEST(LidarGainTest, OneRayInUnknownSpaceCountsEveryVoxelItPasses) {
  const FakeMap map;
  // Level, along +x from x = 0.05 m for 10.5 m: voxels 0 to 52 (x = 10.55 m).
  const LidarGain level(SingleBeam(0.0), OneYaw());
  ASSERT_EQ(level.rays(), 1u);
  EXPECT_EQ(level.Evaluate(map, {0.05, 0.1, 0.1}, 0.0).voxels, 53.0);
  // Pitched down and yawed: what CastRay visits from the sensor along the rotated beam.
  const LidarGain pitched(SingleBeam(15.0), OneYaw());
  const Vector3d p_O(0.37, -1.21, 0.93);
  const double yaw = 0.7;
  const Vector3d d_O = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()) *
                       Eigen::AngleAxisd(15.0 * kPi / 180.0, Vector3d::UnitY()) * Vector3d::UnitX();
  const size_t expected = voxel::CastRay(map.grid(), p_O, p_O + 10.5 * d_O,
                                         [](const voxel::VoxelIndex&) { return true; });
  EXPECT_GT(expected, 53u);
  const ViewpointGain gain = pitched.Evaluate(map, p_O, yaw);
  EXPECT_EQ(gain.voxels, static_cast<double>(expected));
  EXPECT_DOUBLE_EQ(gain.yaw, yaw);
  // A shorter configured range: voxels 0 to 20 (x = 4.05 m).
  GainConfig short_range = OneYaw();
  short_range.max_range_m = 4.0;
  EXPECT_EQ(LidarGain(SingleBeam(0.0), short_range).Evaluate(map, {0.05, 0.1, 0.1}, 0.0).voxels,
            21.0);
}

TEST(LidarGainTest, SelectsTheStridedBeamsOfTheLidar) {
  // 200 columns by 3 (0, 3, ..., 198) and 32 beams by 2 (0, 2, ..., 30).
  const LidarGain gain(sensing::LidarConfig{}, GainConfig{});
  EXPECT_EQ(gain.rays(), 67u * 16u);
  EXPECT_EQ(gain.range_m(), 10.5);
  GainConfig every;
  every.azimuth_stride = 1;
  every.beam_stride = 1;
  EXPECT_EQ(LidarGain(sensing::LidarConfig{}, every).rays(), 200u * 32u);
}

TEST(LidarGainTest, MatchesABruteForceReferenceOnRandomWorlds) {
  std::mt19937 rng(20210521);
  const auto uniform = [&rng](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  const auto integer = [&rng](int lo, int hi) {
    return std::uniform_int_distribution<int>(lo, hi)(rng);
  };
  int nonzero = 0;
  int turned = 0;  // viewpoints whose best yaw is not the hint
  for (int world = 0; world < 24; ++world) {
    FakeMap map;
    for (int i = 0; i < 4; ++i) {
      const Vector3d c(uniform(-6, 6), uniform(-6, 6), uniform(-2, 2));
      const Vector3d h(uniform(1, 6), uniform(1, 6), uniform(1, 4));
      map.AddObserved(c - h, c + h);
    }
    for (int i = 0; i < 10; ++i) {
      const Vector3d c(uniform(-8, 8), uniform(-8, 8), uniform(-3, 3));
      const Vector3d h(uniform(0.1, 1.5), uniform(0.1, 1.5), uniform(0.1, 1.5));
      map.AddObstacle(c - h, c + h);
    }
    // The first world uses the defaults; the others random lidars and strides.
    sensing::LidarConfig lidar;
    GainConfig config;
    if (world > 0) {
      lidar.num_beams = integer(1, 12);
      lidar.vertical_fov_deg = uniform(0, 60);
      lidar.points_per_revolution = integer(1, 48);
      lidar.max_range_m = uniform(2, 8);
      lidar.mount_pitch_down_deg = uniform(-30, 30);
      lidar.mount_translation_m = {uniform(-0.3, 0.3), uniform(-0.3, 0.3), uniform(-0.3, 0.3)};
      config.num_yaws = integer(1, 6);
      config.azimuth_stride = integer(1, 4);
      config.beam_stride = integer(1, 3);
      config.max_range_m = integer(0, 1) == 0 ? 0.0 : uniform(1, 6);
    }
    const LidarGain gain(lidar, config);
    for (int i = 0; i < (world == 0 ? 4 : 12); ++i) {
      const Vector3d p_O(uniform(-6, 6), uniform(-6, 6), uniform(-2, 2));
      const double hint = uniform(-4, 4);
      const ViewpointGain expected = ReferenceGain(lidar, config, map, p_O, hint);
      const ViewpointGain actual = gain.Evaluate(map, p_O, hint);
      ASSERT_EQ(actual.voxels, expected.voxels) << "world " << world << " viewpoint " << i;
      ASSERT_EQ(actual.yaw, expected.yaw) << "world " << world << " viewpoint " << i;
      nonzero += actual.voxels > 0 ? 1 : 0;
      turned += actual.yaw != WrapAngle(hint) ? 1 : 0;
    }
  }
  // Not a vacuous comparison: most viewpoints see something, many prefer another yaw.
  EXPECT_GT(nonzero, 200);
  EXPECT_GT(turned, 50);
}

TEST(LidarGainTest, AnOccupiedVoxelStopsTheRayAndIsNotCounted) {
  FakeMap map;
  // An observed wall from x = 2.0 m: the ray from x = 0.05 m counts voxels 0 to 9 only.
  map.AddObserved({2.0, -1.0, -1.0}, {2.4, 1.0, 1.0});
  map.AddObstacle({2.0, -1.0, -1.0}, {2.4, 1.0, 1.0});
  EXPECT_EQ(LidarGain(SingleBeam(0.0), OneYaw()).Evaluate(map, {0.05, 0.1, 0.1}, 0.0).voxels, 10.0);
}

TEST(LidarGainTest, NothingBehindAWallCounts) {
  const LidarGain gain(sensing::LidarConfig{}, GainConfig{});
  const Vector3d p_O(0.03, 0.11, 0.07);
  const Vector3d wall_lo(2.0, -kFar, -kFar);
  const Vector3d wall_hi(2.4, kFar, kFar);

  // Unknown space: the wall takes away everything at and behind it.
  FakeMap open;
  FakeMap walled;
  walled.AddObserved(wall_lo, wall_hi);
  walled.AddObstacle(wall_lo, wall_hi);
  const double with_wall = gain.Evaluate(walled, p_O, 0.0).voxels;
  EXPECT_LT(with_wall, gain.Evaluate(open, p_O, 0.0).voxels);
  // Exactly as if all of x >= 2 m were observed free: no ray gets past x = 2 m.
  FakeMap free_beyond;
  free_beyond.AddObserved({2.0, -kFar, -kFar}, Vector3d::Constant(kFar));
  EXPECT_EQ(with_wall, gain.Evaluate(free_beyond, p_O, 0.0).voxels);

  // Observed free before the wall, unknown only behind it: nothing to see.
  FakeMap known_front;
  known_front.AddObserved(Vector3d::Constant(-kFar), {2.4, kFar, kFar});
  EXPECT_GT(gain.Evaluate(known_front, p_O, 0.0).voxels, 0.0);
  known_front.AddObstacle(wall_lo, wall_hi);
  EXPECT_EQ(gain.Evaluate(known_front, p_O, 0.0).voxels, 0.0);
}

TEST(LidarGainTest, AnEnclosedObservedRoomHasNoGain) {
  FakeMap room;
  room.AddObserved({-3, -3, -3}, {3, 3, 3});
  const LidarGain gain(sensing::LidarConfig{}, GainConfig{});
  const Vector3d p_O(0.05, 0.13, 0.07);
  EXPECT_GT(gain.Evaluate(room, p_O, 0.0).voxels, 0.0);
  for (int axis = 0; axis < 3; ++axis) {
    Vector3d lo(-3, -3, -3);
    Vector3d hi(3, 3, 3);
    hi[axis] = -2.6;
    room.AddObstacle(lo, hi);
    hi[axis] = 3;
    lo[axis] = 2.6;
    room.AddObstacle(lo, hi);
  }
  EXPECT_EQ(gain.Evaluate(room, p_O, 0.0).voxels, 0.0);
}

// The yaws Evaluate tries (4 from the hint), one at a time.
std::vector<double> GainPerYaw(const MapQuery& map, const Vector3d& p_O, double hint) {
  const LidarGain single(sensing::LidarConfig{}, OneYaw());
  std::vector<double> gains(4);
  for (int k = 0; k < 4; ++k) {
    gains[k] = single.Evaluate(map, p_O, WrapAngle(hint + kPi / 2 * k)).voxels;
  }
  return gains;
}

// Evaluate returns the largest of the tried yaws' gains, with the first yaw that has it.
void ExpectBestOfTheTriedYaws(const MapQuery& map, const Vector3d& p_O, double hint) {
  const std::vector<double> gains = GainPerYaw(map, p_O, hint);
  const auto max = std::max_element(gains.begin(), gains.end());
  const ViewpointGain best =
      LidarGain(sensing::LidarConfig{}, GainConfig{}).Evaluate(map, p_O, hint);
  EXPECT_EQ(best.voxels, *max) << "hint " << hint;
  EXPECT_NEAR(best.yaw, WrapAngle(hint + kPi / 2 * static_cast<double>(max - gains.begin())), 1e-12)
      << "hint " << hint;
}

TEST(LidarGainTest, FacesUnknownSpaceBelowAhead) {
  // The mount pitches the sensor 15 deg down: facing +x, rays go down to 37.5 deg ahead but only
  // to 7.5 deg behind, so unknown space 1.5 m below and ahead is best seen facing it.
  const LidarGain gain(sensing::LidarConfig{}, GainConfig{});
  const Vector3d p_O(0.05, 0.07, 0.03);
  FakeMap ahead;
  ObserveAllBut(ahead, {1.0, -kFar, -kFar}, {kFar, kFar, p_O.z() - 1.5});
  const std::vector<double> gains = GainPerYaw(ahead, p_O, 0.0);
  EXPECT_GT(gains[0], gains[1]);
  EXPECT_GT(gains[0], gains[3]);
  EXPECT_GT(gains[1], gains[2]);
  EXPECT_GT(gains[3], gains[2]);
  for (const double hint : {0.0, kPi / 2, -2.0}) ExpectBestOfTheTriedYaws(ahead, p_O, hint);
  EXPECT_NEAR(gain.Evaluate(ahead, p_O, 0.0).yaw, 0.0, 1e-12);
  // From pi / 2 the fourth yaw tried is 2 pi.
  EXPECT_NEAR(WrapAngle(gain.Evaluate(ahead, p_O, kPi / 2).yaw + 0.5), 0.5, 1e-12);

  // Mirrored: behind and below, facing -x wins.
  FakeMap behind;
  ObserveAllBut(behind, {-kFar, -kFar, -kFar}, {-1.0, kFar, p_O.z() - 1.5});
  EXPECT_NEAR(std::abs(gain.Evaluate(behind, p_O, 0.0).yaw), kPi, 1e-12);
  // Unknown space to one side (+y beyond 1 m).
  FakeMap side;
  ObserveAllBut(side, {-kFar, 1.0, -kFar}, Vector3d::Constant(kFar));
  ExpectBestOfTheTriedYaws(side, p_O, 0.3);
}

TEST(LidarGainTest, TiesKeepTheFirstYawTried) {
  // One beam pitched straight up from a voxel centre: every yaw sees the same column of voxels.
  const FakeMap map;
  GainConfig config;
  config.num_yaws = 3;
  const ViewpointGain up =
      LidarGain(SingleBeam(-90.0), config).Evaluate(map, {0.1, 0.1, 0.05}, 1.0);
  EXPECT_EQ(up.voxels, 53.0);
  EXPECT_EQ(up.yaw, 1.0);
  // Nothing to see from any yaw.
  FakeMap observed;
  observed.AddObserved(Vector3d::Constant(-kFar), Vector3d::Constant(kFar));
  const ViewpointGain none =
      LidarGain(sensing::LidarConfig{}, GainConfig{}).Evaluate(observed, {0.1, 0.1, 0.1}, 4.0);
  EXPECT_EQ(none.voxels, 0.0);
  EXPECT_EQ(none.yaw, WrapAngle(4.0));
}

TEST(LidarGainTest, ConfigErrorsNameTheField) {
  EXPECT_TRUE(ValidateConfig(GainConfig{}, "gain").ok());
  GainConfig config;
  config.num_yaws = 0;
  ConfigErrors errors = ValidateConfig(config, "gain");
  ASSERT_EQ(errors.errors().size(), 1u);
  EXPECT_EQ(errors.errors()[0].path, "gain.num_yaws");
  EXPECT_EQ(errors.errors()[0].message, "0: must be >= 1");

  config.azimuth_stride = 0;
  config.beam_stride = -1;
  config.max_range_m = std::nan("");
  errors = ValidateConfig(config, "gain");
  ASSERT_EQ(errors.errors().size(), 4u);
  EXPECT_EQ(errors.errors()[1].path, "gain.azimuth_stride");
  EXPECT_EQ(errors.errors()[2].path, "gain.beam_stride");
  EXPECT_EQ(errors.errors()[3].path, "gain.max_range_m");
  config = GainConfig{};
  config.max_range_m = -1.0;
  EXPECT_FALSE(ValidateConfig(config, "gain").ok());

  GTEST_FLAG_SET(death_test_style, "threadsafe");
  config = GainConfig{};
  config.num_yaws = 0;
  EXPECT_DEATH(LidarGain(sensing::LidarConfig{}, config), "gain.num_yaws");
  const FakeMap map;
  const LidarGain gain(sensing::LidarConfig{}, GainConfig{});
  EXPECT_DEATH(gain.Evaluate(map, {std::nan(""), 0, 0}, 0.0), "not finite");
}

TEST(LidarGainTest, IsDeterministicAndBindsToAMap) {
  FakeMap map;
  map.AddObserved({-4, -4, -2}, {1, 4, 2});
  map.AddObstacle({-1, 2, -2}, {1, 2.4, 2});
  const LidarGain gain(sensing::LidarConfig{}, GainConfig{});
  const Vector3d p_O(-0.3, 0.4, 0.1);
  const ViewpointGain first = gain.Evaluate(map, p_O, 0.4);
  const ViewpointGain second = gain.Evaluate(map, p_O, 0.4);
  EXPECT_GT(first.voxels, 0.0);
  EXPECT_EQ(first.voxels, second.voxels);
  EXPECT_EQ(first.yaw, second.yaw);
  GainFunction bound;
  {
    const LidarGain temporary(sensing::LidarConfig{}, GainConfig{});
    bound = temporary.Bind(map);
  }  // the function keeps its own model
  const ViewpointGain via_function = bound(p_O, 0.4);
  EXPECT_EQ(via_function.voxels, first.voxels);
  EXPECT_EQ(via_function.yaw, first.yaw);
}

// A room 10 x 8 x 3 m (inside) with 0.4 m walls, observed for x < 1 m, around p_O = (-1, 0, 0).
void AddRoom(FakeMap& map) {
  const Vector3d lo(-5.4, -4.4, -1.9);
  const Vector3d hi(5.4, 4.4, 1.9);
  map.AddObserved(lo, {1.0, hi.y(), hi.z()});
  for (int axis = 0; axis < 3; ++axis) {
    Vector3d wall_hi = hi;
    wall_hi[axis] = lo[axis] + 0.4;
    map.AddObstacle(lo, wall_hi);
    Vector3d wall_lo = lo;
    wall_lo[axis] = hi[axis] - 0.4;
    map.AddObstacle(wall_lo, hi);
  }
}

// The same room as a window ESDF (states only), as the planning node's LayerMapQuery sees it.
voxel::EsdfLayer RoomLayer() {
  FakeMap room;
  AddRoom(room);
  voxel::EsdfLayer esdf{voxel::LayerConfig{}};
  const voxel::Grid& grid = esdf.grid();
  for (int z = -10; z < 10; ++z) {
    for (int y = -22; y < 22; ++y) {
      for (int x = -27; x < 5; ++x) {
        const voxel::VoxelIndex v(x, y, z);
        const VoxelState state = room.GainState(v);
        if (state == VoxelState::kUnknown) continue;
        voxel::EsdfBlock& block = esdf.Allocate(grid.BlockOf(v));
        block.at(grid.Linear(grid.LocalOf(v))).state = state;
      }
    }
  }
  return esdf;
}

double MillisecondsPerEvaluate(const LidarGain& gain, const MapQuery& map, const Vector3d& p_O,
                               double* voxels) {
  constexpr int kRuns = 10;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < kRuns; ++i) *voxels = gain.Evaluate(map, p_O, 0.1 * i).voxels;
  const std::chrono::duration<double, std::milli> elapsed =
      std::chrono::steady_clock::now() - start;
  return elapsed.count() / kRuns;
}

TEST(LidarGainTest, ReportsTheTimePerEvaluate) {
  const LidarGain gain(sensing::LidarConfig{}, GainConfig{});
  const Vector3d p_O(-1.0, 0.0, 0.0);
  const FakeMap unknown;
  FakeMap room;
  AddRoom(room);
  const voxel::EsdfLayer room_layer = RoomLayer();
  const LayerMapQuery room_query(room_layer);
  double voxels[3] = {};
  const double ms[3] = {MillisecondsPerEvaluate(gain, unknown, p_O, &voxels[0]),
                        MillisecondsPerEvaluate(gain, room, p_O, &voxels[1]),
                        MillisecondsPerEvaluate(gain, room_query, p_O, &voxels[2])};
  std::cout << "LidarGain at defaults: " << gain.rays() << " rays per yaw, "
            << gain.config().num_yaws << " yaws\n"
            << "  unknown space (FakeMap):  " << ms[0] << " ms, " << voxels[0] << " voxels\n"
            << "  room (FakeMap):           " << ms[1] << " ms, " << voxels[1] << " voxels\n"
            << "  room (LayerMapQuery):     " << ms[2] << " ms, " << voxels[2] << " voxels\n";
  EXPECT_EQ(voxels[1], voxels[2]);
  EXPECT_LT(voxels[1], voxels[0]);
}

}  // namespace
}  // namespace glocal::planning
