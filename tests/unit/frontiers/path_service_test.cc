#include "glocal/frontiers/path_service.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include "glocal/voxel/esdf.h"
#include "glocal/voxel/queries.h"
#include "synthetic_maps.h"

namespace glocal::frontiers {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3i;
using voxel::UnknownSpace;

// A 6 x 6 x 3 m room (voxels [0, 29] x [0, 29] x [0, 14]) with a 0.4 m thick wall across it at
// x in [2.8, 3.2) m that leaves a 3 m gap at y >= 3 m.
test::FreeShape Room() {
  return [](const voxel::VoxelIndex& v) {
    if (!test::InBox({0, 0, 0}, {29, 29, 14})(v)) return false;
    return !(v.x() >= 14 && v.x() <= 15 && v.y() < 15);
  };
}

voxel::EsdfLayer RoomEsdf() { return test::MakeEsdf({0, 0, 0}, {29, 29, 14}, Room()); }

TEST(SubmapClearance, IsTheConservativeEsdfExactlyInOneByte) {
  const voxel::EsdfLayer esdf = RoomEsdf();
  const SubmapClearance clearance(esdf);
  EXPECT_TRUE(clearance.exact());
  const voxel::Grid& grid = esdf.grid();
  size_t free = 0, occupied = 0;
  for (const voxel::BlockIndex& b : esdf.SortedBlocks()) {
    const voxel::EsdfBlock& block = *esdf.Find(b);
    for (int32_t i = 0; i < grid.voxels_per_block(); ++i) {
      const voxel::VoxelIndex v = grid.GlobalOf(b, grid.Unlinear(i));
      const voxel::EsdfVoxel& e = block.at(i);
      EXPECT_EQ(clearance.Occupied(v), e.state == voxel::VoxelState::kOccupied);
      occupied += e.state == voxel::VoxelState::kOccupied;
      free += e.state == voxel::VoxelState::kFree;
      const double expected = e.state == voxel::VoxelState::kFree ? e.conservative_distance_m : 0.0;
      EXPECT_EQ(clearance.Clearance(v), expected) << v.transpose();
    }
  }
  EXPECT_GT(free, 10000u);
  EXPECT_GT(occupied, 1000u);
  // Far outside: unknown.
  EXPECT_EQ(clearance.Clearance({500, 0, 0}), 0.0);
  EXPECT_FALSE(clearance.Occupied({500, 0, 0}));
  // A twelfth of the ESDF's 12 bytes per voxel (plus the block indices and levels).
  EXPECT_EQ(clearance.num_blocks(), esdf.SortedBlocks().size());
  EXPECT_LT(clearance.MemoryBytes(), esdf.SortedBlocks().size() * 4096 * 12 / 10);
}

TEST(SubmapClearance, ManyDistinctDistancesAreRoundedDown) {
  // A 10 m clamp at 0.2 m voxels: a ball of 16 m across, whose walls are seen at every angle,
  // holds more distinct distances (up to 8 m) than a byte has levels for.
  const auto ball = [](const voxel::VoxelIndex& v) {
    return (v - Vector3i(40, 40, 40)).squaredNorm() <= 39 * 39;
  };
  const voxel::TsdfLayer tsdf = test::MakeTsdf({0, 0, 0}, {80, 80, 80}, ball);
  voxel::EsdfConfig config;
  config.max_distance_m = 10.0;
  voxel::EsdfLayer esdf{tsdf.config()};
  voxel::EsdfIntegrator(config).Update(tsdf, esdf);
  const SubmapClearance clearance(esdf);
  EXPECT_FALSE(clearance.exact());
  const voxel::Grid& grid = esdf.grid();
  std::vector<std::pair<double, double>> pairs;  // (ESDF, clearance) of every free voxel
  for (const voxel::BlockIndex& b : esdf.SortedBlocks()) {
    const voxel::EsdfBlock& block = *esdf.Find(b);
    for (int32_t i = 0; i < grid.voxels_per_block(); ++i) {
      const voxel::EsdfVoxel& e = block.at(i);
      if (e.state != voxel::VoxelState::kFree) continue;
      pairs.emplace_back(e.conservative_distance_m,
                         clearance.Clearance(grid.GlobalOf(b, grid.Unlinear(i))));
    }
  }
  double largest = 0.0;
  for (const auto& [esdf_m, ours] : pairs) largest = std::max(largest, esdf_m);
  // Never more than the ESDF, less by under one level spacing, the largest exact.
  size_t above = 0, too_low = 0;
  for (const auto& [esdf_m, ours] : pairs) {
    above += ours > esdf_m;
    too_low += ours <= esdf_m - largest / 253.0 - 1e-6;
    if (esdf_m == largest) {
      EXPECT_EQ(ours, largest);
    }
  }
  EXPECT_EQ(above, 0u);
  EXPECT_EQ(too_low, 0u);
  EXPECT_GT(largest, 7.5);
}

// A view over one submap, with its spatial index.
struct OneSubmap {
  OneSubmap(const voxel::EsdfLayer& esdf, const Pose4Dof& T_O_M)
      : grid(esdf.config()), index(voxel::SpatialIndexConfig{}) {
    clearances.emplace(0, SubmapClearance(esdf));
    poses[0] = T_O_M;
    index.Insert(0, T_O_M, grid, esdf.SortedBlocks());
  }
  SubmapsView View() const { return SubmapsView(clearances, poses, index, grid); }

  voxel::Grid grid;
  voxel::SpatialIndex index;
  std::map<uint32_t, SubmapClearance> clearances;
  std::map<uint32_t, Pose4Dof> poses;
};

TEST(SubmapsView, OneSubmapAtTheOriginAnswersAsTheEsdfQueries) {
  const voxel::EsdfLayer esdf = RoomEsdf();
  const OneSubmap one(esdf, Pose4Dof());
  const SubmapsView view = one.View();
  // Through the 3 m gap at y = 4.5 m: yes; through the wall: no; a 1.5 m ball does not fit.
  EXPECT_TRUE(view.SegmentTraversable({1.0, 4.5, 1.5}, {5.0, 4.5, 1.5}, 0.6));
  EXPECT_FALSE(view.SegmentTraversable({1.0, 1.0, 1.5}, {5.0, 1.0, 1.5}, 0.2));
  EXPECT_FALSE(view.SegmentTraversable({1.5, 4.5, 1.5}, {4.5, 4.5, 1.5}, 1.5));
  // Sight lines: the wall blocks, the gap does not; unknown space (outside the room) does not.
  EXPECT_FALSE(view.Visible({1.0, 1.0, 1.5}, {5.0, 1.0, 1.5}));
  EXPECT_TRUE(view.Visible({1.0, 4.5, 1.5}, {5.0, 4.5, 1.5}));
  EXPECT_TRUE(view.Visible({50.0, 50.0, 1.5}, {60.0, 50.0, 1.5}));
  // Unknown space is an obstacle for traversal.
  EXPECT_FALSE(view.SegmentTraversable({50.0, 50.0, 1.5}, {60.0, 50.0, 1.5}, 0.1));

  // Random segments in and around the room: the same answers as the ESDF's own query.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> x(-0.5, 6.5), y(-0.5, 6.5), z(-0.5, 3.5), r(0.0, 1.2);
  int traversable = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vector3d a(x(rng), y(rng), z(rng)), b(x(rng), y(rng), z(rng));
    const double radius = r(rng);
    const bool ours = view.SegmentTraversable(a, b, radius);
    ASSERT_EQ(ours, voxel::IsSegmentTraversable(esdf, a, b, radius, UnknownSpace::kConservative))
        << a.transpose() << " -> " << b.transpose() << " r " << radius;
    traversable += ours;
  }
  EXPECT_GT(traversable, 40);
}

TEST(SubmapsView, MovesWithItsSubmap) {
  // The room in a submap turned by 90 degrees and shifted: a voxel d of M is voxel
  // (-d.y - 1, d.x, d.z) of O relative to the offset, so centres map to centres.
  const voxel::EsdfLayer esdf = RoomEsdf();
  const Pose4Dof T_O_M(Vector3d(10.0, -4.0, 0.6), std::numbers::pi / 2.0);
  const OneSubmap at_origin(esdf, Pose4Dof());
  const OneSubmap moved(esdf, T_O_M);
  const SubmapsView a = at_origin.View();
  const SubmapsView b = moved.View();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> x(-0.5, 6.5), y(-0.5, 6.5), z(-0.5, 3.5), r(0.0, 0.8);
  int traversable = 0;
  for (int i = 0; i < 1000; ++i) {
    const Vector3d p(x(rng), y(rng), z(rng)), q(x(rng), y(rng), z(rng));
    const double radius = r(rng);
    const bool here = a.SegmentTraversable(p, q, radius);
    EXPECT_EQ(b.SegmentTraversable(T_O_M * p, T_O_M * q, radius), here);
    EXPECT_EQ(b.Visible(T_O_M * p, T_O_M * q), a.Visible(p, q));
    EXPECT_EQ(b.ClearanceAt(T_O_M * p), a.ClearanceAt(p));
    traversable += here;
  }
  EXPECT_GT(traversable, 20);
  // Where the room is not any more: nothing.
  EXPECT_EQ(b.ClearanceAt({3.0, 2.0, 1.5}), 0.0);
}

TEST(SubmapsView, APathThroughSpaceNoSingleSubmapSawWhole) {
  // A 10 m corridor, 3 m wide and tall; submap 0 saw x < 7 m, submap 1 x >= 3 m: neither saw
  // both ends, and where one's unknown space comes within 1.2 m the other's walls are farther.
  const test::FreeShape corridor = test::InBox({0, 0, 0}, {49, 14, 14});
  const auto first_half = [](const voxel::VoxelIndex& v) { return v.x() < 35; };
  const auto second_half = [](const voxel::VoxelIndex& v) { return v.x() >= 15; };
  const voxel::EsdfLayer esdf0 =
      test::MakeEsdf(test::MakeTsdf({0, 0, 0}, {49, 14, 14}, corridor, false, first_half));
  const voxel::EsdfLayer esdf1 =
      test::MakeEsdf(test::MakeTsdf({0, 0, 0}, {49, 14, 14}, corridor, false, second_half));
  const voxel::Grid grid{voxel::LayerConfig{}};
  voxel::SpatialIndex index{voxel::SpatialIndexConfig{}};
  std::map<uint32_t, SubmapClearance> clearances;
  std::map<uint32_t, Pose4Dof> poses{{0, Pose4Dof()}, {1, Pose4Dof()}};
  clearances.emplace(0, SubmapClearance(esdf0));
  clearances.emplace(1, SubmapClearance(esdf1));
  index.Insert(0, poses[0], grid, esdf0.SortedBlocks());
  index.Insert(1, poses[1], grid, esdf1.SortedBlocks());
  const SubmapsView both(clearances, poses, index, grid);
  const Vector3d a(1.5, 1.5, 1.5), b(8.5, 1.5, 1.5);
  EXPECT_TRUE(both.SegmentTraversable(a, b, 1.0));
  // Either submap alone: the other half is unknown, an obstacle.
  for (uint32_t only : {0u, 1u}) {
    std::map<uint32_t, SubmapClearance> one;
    one.emplace(only, clearances.at(only));
    const SubmapsView view(one, poses, index, grid);
    EXPECT_FALSE(view.SegmentTraversable(a, b, 1.0)) << "submap " << only;
  }
}

// Skeletons of hand-made vertices with a view that lets everything through.
class OpenView : public TraversabilityView {
 public:
  bool SegmentTraversable(const Vector3d&, const Vector3d&, double) const override { return true; }
  bool Visible(const Vector3d&, const Vector3d&) const override { return true; }
};

struct LineSubmap {
  LineSubmap() {
    // Vertices every metre along x from 0 to 10 m at y = 1.5, z = 1.5.
    std::vector<SkeletonVertex> vertices;
    std::vector<std::pair<uint32_t, uint32_t>> edges;
    std::vector<voxel::BlockIndex> blocks;
    for (uint32_t i = 0; i <= 10; ++i) {
      vertices.push_back({Vector3d(i, 1.5, 1.5), 2.0f});
      if (i > 0) edges.emplace_back(i - 1, i);
      blocks.push_back(grid.BlockOfPoint(vertices.back().p_M));
    }
    std::sort(blocks.begin(), blocks.end(), voxel::IndexLess);
    blocks.erase(std::unique(blocks.begin(), blocks.end()), blocks.end());
    skeletons.emplace(3, SkeletonGraph(std::move(vertices), edges, 1.1));
    poses[3] = Pose4Dof();
    index.Insert(3, poses[3], grid, blocks);
  }

  voxel::Grid grid{voxel::LayerConfig{}};
  voxel::SpatialIndex index{voxel::SpatialIndexConfig{}};
  std::map<uint32_t, SkeletonGraph> skeletons;
  std::map<uint32_t, Pose4Dof> poses;
  OpenView view;
  PathSearch search{PathSearchConfig{}, SkeletonsIn(skeletons), poses, index, view};
};

FrontierCluster Cluster(std::vector<Vector3d> points) {
  FrontierCluster c;
  c.points_O = std::move(points);
  for (const Vector3d& p : c.points_O) c.centroid_O += p / static_cast<double>(c.points_O.size());
  c.owners = {3};
  return c;
}

TEST(AnswerPathRequest, ClosestReachableFrontierWithItsIndex) {
  const LineSubmap line;
  FrontierSet set;
  set.clusters.push_back(Cluster({{9.5, 1.5, 1.5}, {9.5, 2.0, 1.5}}));
  set.clusters.push_back(Cluster({{3.2, 1.5, 1.5}}));
  const PathAnswer answer = AnswerPathRequest({.start_O = {0.2, 1.5, 1.5}}, &set, 1, line.search);
  ASSERT_EQ(answer.status, PathStatus::kFound) << answer.reason;
  EXPECT_EQ(answer.frontier_id, 1u);
  EXPECT_TRUE(answer.reason.empty());
  ASSERT_FALSE(answer.path.waypoints.empty());
  EXPECT_EQ(answer.path.waypoints.front().submap_id, 3u);
  EXPECT_EQ(answer.path.waypoints.back().p_M, Vector3d(3.2, 1.5, 1.5));
  EXPECT_NEAR(answer.path.length_m, 3.0, 1e-9);
}

TEST(AnswerPathRequest, ExcludedFrontiersAreSkippedAndAllExcludedIsNotExplored) {
  const LineSubmap line;
  FrontierSet set;
  set.clusters.push_back(Cluster({{9.5, 1.5, 1.5}, {9.5, 2.0, 1.5}}));
  set.clusters.push_back(Cluster({{3.2, 1.5, 1.5}}));
  // A point 1 m from the near frontier's voxel excludes it at 1 m, not at 0.9 m.
  PathRequest request{.start_O = {0.2, 1.5, 1.5}};
  request.exclude_O = {{3.2, 2.5, 1.5}};
  request.exclude_radius_m = 0.9;
  EXPECT_EQ(AnswerPathRequest(request, &set, 1, line.search).frontier_id, 1u);
  request.exclude_radius_m = 1.0;
  PathAnswer answer = AnswerPathRequest(request, &set, 1, line.search);
  ASSERT_EQ(answer.status, PathStatus::kFound) << answer.reason;
  EXPECT_EQ(answer.frontier_id, 0u);  // the index in the set, not among the ones left
  // Both excluded: unreachable, so the mission does not end as complete.
  request.exclude_O.push_back({9.5, 2.0, 1.0});
  answer = AnswerPathRequest(request, &set, 1, line.search);
  EXPECT_EQ(answer.status, PathStatus::kUnreachable);
  EXPECT_EQ(answer.reason, "every frontier left (2) is excluded: path execution gave up on each");
  // Bad exclusions are rejected.
  request.exclude_O = {{std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0}};
  EXPECT_EQ(AnswerPathRequest(request, &set, 1, line.search).status, PathStatus::kRejected);
  request.exclude_O.clear();
  request.exclude_radius_m = -1.0;
  EXPECT_EQ(AnswerPathRequest(request, &set, 1, line.search).status, PathStatus::kRejected);
}

TEST(AnswerPathRequest, APointGoal) {
  const LineSubmap line;
  PathRequest request;
  request.start_O = {0.2, 1.5, 1.5};
  request.to_closest_frontier = false;
  request.goal_O = {7.0, 1.5, 1.5};
  const PathAnswer answer = AnswerPathRequest(request, nullptr, 1, line.search);
  ASSERT_EQ(answer.status, PathStatus::kFound) << answer.reason;
  EXPECT_EQ(answer.path.waypoints.back().p_M, Vector3d(7.0, 1.5, 1.5));
  EXPECT_NEAR(answer.path.length_m, 6.8, 1e-9);
}

TEST(AnswerPathRequest, SaysWhyWhenThereIsNoPath) {
  const LineSubmap line;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  FrontierSet set;
  set.clusters.push_back(Cluster({{9.5, 1.5, 1.5}}));
  // A non-finite start or goal is rejected.
  PathAnswer a = AnswerPathRequest({.start_O = {nan, 0.0, 0.0}}, &set, 1, line.search);
  EXPECT_EQ(a.status, PathStatus::kRejected);
  EXPECT_EQ(a.reason, "the start is not finite");
  a = AnswerPathRequest(
      {.start_O = {0.2, 1.5, 1.5}, .to_closest_frontier = false, .goal_O = {0.0, nan, 0.0}}, &set,
      1, line.search);
  EXPECT_EQ(a.status, PathStatus::kRejected);
  EXPECT_EQ(a.reason, "the goal is not finite");
  a = AnswerPathRequest({.start_O = {0.2, 1.5, 1.5}, .avoid_O = {{1.0, 1.5, 1.5}, {nan, 0.0, 0.0}}},
                        &set, 1, line.search);
  EXPECT_EQ(a.status, PathStatus::kRejected);
  EXPECT_EQ(a.reason, "a point to avoid is not finite");
  // No set yet, or no submap: not known, not "explored".
  a = AnswerPathRequest({.start_O = {0.2, 1.5, 1.5}}, nullptr, 1, line.search);
  EXPECT_EQ(a.status, PathStatus::kUnreachable);
  EXPECT_EQ(a.reason, "no frontier set computed yet");
  const FrontierSet empty;
  a = AnswerPathRequest({.start_O = {0.2, 1.5, 1.5}}, &empty, 0, line.search);
  EXPECT_EQ(a.status, PathStatus::kUnreachable);
  // Checked with submaps that hold no candidate at all: nothing is known yet either.
  a = AnswerPathRequest({.start_O = {0.2, 1.5, 1.5}}, &empty, 1, line.search);
  EXPECT_EQ(a.status, PathStatus::kUnreachable);
  EXPECT_EQ(a.reason, "the submaps hold no frontier candidate yet");
  // Checked, with candidates, and every one observed or in a small cluster: explored.
  FrontierSet checked;
  checked.candidates = 26;
  a = AnswerPathRequest({.start_O = {0.2, 1.5, 1.5}}, &checked, 1, line.search);
  EXPECT_EQ(a.status, PathStatus::kNoFrontierLeft);
  // Far from every vertex: no start, with the search's reason.
  a = AnswerPathRequest({.start_O = {40.0, 1.5, 1.5}}, &set, 1, line.search);
  EXPECT_EQ(a.status, PathStatus::kNoStart);
  EXPECT_FALSE(a.reason.empty());
  EXPECT_TRUE(a.path.waypoints.empty());
  // A frontier farther than the reach distance from every vertex: unreachable.
  FrontierSet far;
  far.clusters.push_back(Cluster({{5.0, 20.0, 1.5}}));
  a = AnswerPathRequest({.start_O = {0.2, 1.5, 1.5}}, &far, 1, line.search);
  EXPECT_EQ(a.status, PathStatus::kUnreachable);
  EXPECT_FALSE(a.reason.empty());
}

TEST(FirstOfShortestTour, LeavesANearFrontierForLaterOnlyWhenTheRestLiesBeyondIt) {
  // Goals on a line, the start at 0: costs are distances.
  const auto first = [](std::vector<double> x) {
    std::vector<double> from_start;
    std::vector<std::vector<double>> between(x.size(), std::vector<double>(x.size()));
    for (size_t i = 0; i < x.size(); ++i) {
      from_start.push_back(std::abs(x[i]));
      for (size_t j = 0; j < x.size(); ++j) between[i][j] = std::abs(x[i] - x[j]);
    }
    return FirstOfShortestTour(from_start, between);
  };
  // -1 first, then 3 and 4: 1 + 4 + 1 = 6 (3 first: 3 + 1 + 5 = 9).
  EXPECT_EQ(first({3.0, -1.0, 4.0}), 1u);
  // 1 is the closest, but -2 first costs 2 + 7 = 9 and 1 first 1 + 4 + 7 = 12.
  EXPECT_EQ(first({1.0, 3.0, 5.0, -2.0}), 3u);
  EXPECT_EQ(first({7.0}), 0u);
  // Ties go to the lower index.
  EXPECT_EQ(first({-2.0, 2.0}), 0u);
}

TEST(FirstOfShortestTour, MatchesEveryPermutationTried) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> cost(0.5, 20.0);
  for (size_t n = 1; n <= 7; ++n) {
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<double> from_start(n);
      std::vector<std::vector<double>> between(n, std::vector<double>(n, 0.0));
      for (size_t i = 0; i < n; ++i) {
        from_start[i] = cost(rng);
        for (size_t j = 0; j < n; ++j) between[i][j] = i == j ? 0.0 : cost(rng);
      }
      std::vector<size_t> order(n);
      for (size_t i = 0; i < n; ++i) order[i] = i;
      double best = std::numeric_limits<double>::infinity();
      do {
        double c = from_start[order[0]];
        for (size_t k = 1; k < n; ++k) c += between[order[k - 1]][order[k]];
        best = std::min(best, c);
      } while (std::next_permutation(order.begin(), order.end()));
      // The chosen first stop begins a tour of that cost.
      const size_t f = FirstOfShortestTour(from_start, between);
      std::vector<size_t> rest;
      for (size_t i = 0; i < n; ++i) {
        if (i != f) rest.push_back(i);
      }
      double from_f = std::numeric_limits<double>::infinity();
      do {
        double c = from_start[f];
        size_t at = f;
        for (size_t i : rest) c += between[std::exchange(at, i)][i];
        from_f = std::min(from_f, c);
      } while (std::next_permutation(rest.begin(), rest.end()));
      EXPECT_NEAR(from_f, best, 1e-9) << n << " goals, trial " << trial;
    }
  }
}

TEST(AnswerPathRequest, TheTourOrderingFinishesTheShortSideFirst) {
  LineSubmap line;
  // The start links to its nearest vertex only and goals are reached from the vertex beside
  // them, so path lengths run along the line and the tree distances are the distances.
  PathSearchConfig config;
  config.max_start_vertices = 1;
  config.goal_reach_distance_m = 0.5;
  const PathSearch search(config, SkeletonsIn(line.skeletons), line.poses, line.index, line.view);
  FrontierSet set;
  for (double x : {6.0, 8.0, 10.0, 1.0}) set.clusters.push_back(Cluster({{x, 1.5, 1.5}}));
  const PathRequest request{.start_O = {4.0, 1.5, 1.5}};
  const PathAnswer closest = AnswerPathRequest(request, &set, 1, search);
  ASSERT_EQ(closest.status, PathStatus::kFound) << closest.reason;
  EXPECT_EQ(closest.frontier_id, 0u);  // 2 m ahead
  FrontierChoiceConfig tour{.ordering = "tour", .tour_clusters = 8};
  const PathAnswer first = AnswerPathRequest(request, &set, 1, search, tour);
  ASSERT_EQ(first.status, PathStatus::kFound) << first.reason;
  // 3 m back first, then 9 m to the far end: 12 m; ahead first: 2 + 2 + 2 + 9 = 15 m.
  EXPECT_EQ(first.frontier_id, 3u);
  EXPECT_NEAR(first.path.length_m, 3.0, 1e-9);
  EXPECT_EQ(first.path.waypoints.back().p_M, Vector3d(1.0, 1.5, 1.5));
  // A tour of one is the closest.
  tour.tour_clusters = 1;
  EXPECT_EQ(AnswerPathRequest(request, &set, 1, search, tour).frontier_id, 0u);
  // Without a reachable frontier the tour says why, as the closest does.
  FrontierSet far;
  far.clusters.push_back(Cluster({{5.0, 20.0, 1.5}}));
  tour.tour_clusters = 8;
  const PathAnswer none = AnswerPathRequest(request, &far, 1, search, tour);
  EXPECT_EQ(none.status, PathStatus::kUnreachable);
  EXPECT_FALSE(none.reason.empty());
}

TEST(FrontierChoiceConfig, ValidationNamesTheField) {
  FrontierChoiceConfig config{.ordering = "nearest", .tour_clusters = 13};
  const std::string errors = ValidateConfig(config, "choice").ToString();
  EXPECT_NE(errors.find("choice.ordering"), std::string::npos) << errors;
  EXPECT_NE(errors.find("choice.tour_clusters"), std::string::npos) << errors;
}

}  // namespace
}  // namespace glocal::frontiers
