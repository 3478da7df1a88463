#include "glocal/frontiers/path_search.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "../sliding_window/test_support.h"
#include "glocal/frontiers/path_service.h"
#include "glocal/frontiers/skeleton.h"
#include "glocal/sliding_window/sliding_window.h"
#include "glocal/voxel/esdf.h"
#include "glocal/voxel/queries.h"
#include "glocal/voxel/spatial_index.h"
#include "synthetic_maps.h"

namespace glocal::frontiers {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3i;
using Edges = std::vector<std::pair<uint32_t, uint32_t>>;

constexpr double kTolerance = 1e-9;

// Submaps with hand-made skeletons (vertices given in O, stored in M), their poses and the
// spatial index over the blocks their vertices lie in.
struct Submaps {
  std::map<uint32_t, SkeletonGraph> skeletons;
  std::map<uint32_t, Pose4Dof> poses;
  voxel::SpatialIndex index{voxel::SpatialIndexConfig{}};
  voxel::Grid grid{voxel::LayerConfig{}};

  void Add(uint32_t id, const Pose4Dof& T_O_M, const std::vector<Vector3d>& vertices_O,
           const Edges& edges, double radius_m = 1.1) {
    std::vector<SkeletonVertex> vertices;
    std::set<voxel::BlockIndex, decltype(&voxel::IndexLess)> blocks(&voxel::IndexLess);
    for (const Vector3d& p_O : vertices_O) {
      const Vector3d p_M = T_O_M.Inverse() * p_O;
      vertices.push_back({p_M, 2.0f});
      blocks.insert(grid.BlockOfPoint(p_M));
    }
    AddGraph(id, T_O_M, SkeletonGraph(std::move(vertices), edges, radius_m),
             {blocks.begin(), blocks.end()});
  }

  void AddGraph(uint32_t id, const Pose4Dof& T_O_M, SkeletonGraph graph,
                const std::vector<voxel::BlockIndex>& blocks_M) {
    skeletons.emplace(id, std::move(graph));
    poses[id] = T_O_M;
    index.Insert(id, T_O_M, grid, blocks_M);
  }
};

// Axis-aligned walls in O; segments are judged by sampling every centimetre.
class WallsView : public TraversabilityView {
 public:
  explicit WallsView(std::vector<Eigen::AlignedBox3d> walls = {}) : walls_(std::move(walls)) {}

  bool SegmentTraversable(const Vector3d& a_O, const Vector3d& b_O,
                          double radius_m) const override {
    ++segment_calls;
    return Clearance(a_O, b_O) >= radius_m;
  }
  bool Visible(const Vector3d& a_O, const Vector3d& b_O) const override {
    ++visible_calls;
    return Clearance(a_O, b_O) > 0.0;
  }

  mutable size_t segment_calls = 0;
  mutable size_t visible_calls = 0;

 private:
  double Clearance(const Vector3d& a, const Vector3d& b) const {
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.01)));
    double clearance = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= n; ++i) {
      const Vector3d p = a + (b - a) * (static_cast<double>(i) / n);
      for (const Eigen::AlignedBox3d& w : walls_)
        clearance = std::min(clearance, w.exteriorDistance(p));
    }
    return clearance;
  }

  std::vector<Eigen::AlignedBox3d> walls_;
};

Eigen::AlignedBox3d Wall(const Vector3d& lo, const Vector3d& hi) { return {lo, hi}; }

// The path's points in O: start, vertices, goal point.
std::vector<Vector3d> PolylineO(const GlobalPath& path, const std::map<uint32_t, Pose4Dof>& poses) {
  const Result<std::vector<Vector3d>> points = ToOdometry(path, poses);
  EXPECT_TRUE(points.ok()) << points.reason();
  std::vector<Vector3d> out{path.start_O};
  if (points.ok()) out.insert(out.end(), points->begin(), points->end());
  return out;
}

double Length(const std::vector<Vector3d>& points) {
  double length = 0.0;
  for (size_t i = 1; i < points.size(); ++i) length += (points[i] - points[i - 1]).norm();
  return length;
}

// An 8-connected grid of unit spacing in the plane z = origin.z, vertex (i, j) at origin + (i, j).
struct GridGraph {
  std::vector<Vector3d> vertices_O;
  Edges edges;
  int nx;
  int ny;
  Vector3d origin;

  GridGraph(int nx_, int ny_, const Vector3d& origin_) : nx(nx_), ny(ny_), origin(origin_) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) vertices_O.push_back(origin + Vector3d(i, j, 0));
    }
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        for (const auto& [di, dj] : {std::pair{1, 0}, {0, 1}, {1, 1}, {-1, 1}}) {
          if (i + di < 0 || i + di >= nx || j + dj >= ny) continue;
          edges.emplace_back(Id(i, j), Id(i + di, j + dj));
        }
      }
    }
  }
  uint32_t Id(int i, int j) const { return static_cast<uint32_t>(i + nx * j); }
  // Geodesic between grid vertices: the octile distance.
  static double Octile(int di, int dj) {
    const int a = std::abs(di), b = std::abs(dj);
    return std::max(a, b) - std::min(a, b) + std::numbers::sqrt2 * std::min(a, b);
  }
};

TEST(PathSearchTest, GridRoomPathHasTheKnownGeodesicLengthInARotatedSubmap) {
  const GridGraph grid(11, 8, Vector3d(3.0, -2.0, 1.5));
  Submaps submaps;
  // A pose far from identity: a search that compared positions in M would go wrong.
  submaps.Add(7, Pose4Dof(Vector3d(7.0, -3.0, 0.5), 2.0), grid.vertices_O, grid.edges);
  const WallsView view;
  const PathSearchConfig config;
  const PathSearch search(config, SkeletonsIn(submaps.skeletons), submaps.poses, submaps.index,
                          view);

  const Vector3d start = grid.origin + Vector3d(-0.4, 0.3, 0.0);
  const std::vector<Vector3d> goal_points = {grid.origin + Vector3d(10.5, 6.7, 0.4)};
  const PathSearchResult result = search.FindPath(start, {42, goal_points});
  ASSERT_TRUE(result.ok()) << result.reason;
  EXPECT_EQ(result.failure, PathFailure::kNone);
  EXPECT_EQ(result.path->goal_id, 42u);

  // The optimum: a straight start link to a vertex within 3 m, the octile geodesic, and the
  // goal leg from a vertex within 3 m of the goal point.
  double expected = std::numeric_limits<double>::infinity();
  for (int ai = 0; ai < grid.nx; ++ai) {
    for (int aj = 0; aj < grid.ny; ++aj) {
      const double to_a = (grid.vertices_O[grid.Id(ai, aj)] - start).norm();
      if (to_a > config.start_max_distance_m) continue;
      for (int bi = 0; bi < grid.nx; ++bi) {
        for (int bj = 0; bj < grid.ny; ++bj) {
          const double from_b = (grid.vertices_O[grid.Id(bi, bj)] - goal_points[0]).norm();
          if (from_b > config.goal_reach_distance_m) continue;
          expected = std::min(expected, to_a + GridGraph::Octile(bi - ai, bj - aj) + from_b);
        }
      }
    }
  }
  EXPECT_NEAR(result.path->length_m, expected, kTolerance);
  // The waypoints are the vertices (in M, anchored in submap 7) and the goal point.
  const std::vector<Vector3d> polyline = PolylineO(*result.path, submaps.poses);
  EXPECT_NEAR(Length(polyline), expected, 1e-9);
  EXPECT_NEAR((polyline.back() - goal_points[0]).norm(), 0.0, 1e-9);
  for (const AnchoredPoint& w : result.path->waypoints) EXPECT_EQ(w.submap_id, 7u);
  std::cout << "grid room: length " << result.path->length_m << " m (optimum " << expected << "), "
            << result.path->waypoints.size() << " waypoints, " << result.stats.expanded
            << " expansions" << std::endl;
}

TEST(PathSearchTest, KeepsTheShorterOfTwoBranches) {
  // Two ways to T: S - P - T (6 + 2 m) and S - Y - T (2 x 2.02 m). P lies almost on the line to
  // the goal, so it is expanded first and offers T at 8 m; Y then offers 4.04 m. The original's
  // inverted update kept the 8 m offer and returned the long branch.
  const std::vector<Vector3d> v = {
      {0.0, 0.0, 1.0},   // S
      {0.05, 6.0, 1.0},  // P
      {-0.3, 2.0, 1.0},  // Y
      {0.0, 4.0, 1.0},   // T
      {0.0, 8.0, 1.0},   // U, 2 m from the goal
  };
  Submaps submaps;
  submaps.Add(0, Pose4Dof(Vector3d(1, 2, 0), -0.5), v, {{0, 1}, {1, 3}, {0, 2}, {2, 3}, {3, 4}});
  PathSearchConfig config;
  config.start_max_distance_m = 0.5;  // the start links to S only
  const WallsView view;
  const PathSearch search(config, SkeletonsIn(submaps.skeletons), submaps.poses, submaps.index,
                          view);
  const std::vector<Vector3d> goal = {{0.0, 10.0, 1.0}};
  const PathSearchResult result = search.FindPath({0.0, -0.2, 1.0}, {1, goal});
  ASSERT_TRUE(result.ok()) << result.reason;
  const std::vector<Vector3d> polyline = PolylineO(*result.path, submaps.poses);
  // start, S, Y, T, U, goal point.
  ASSERT_EQ(polyline.size(), 6u);
  EXPECT_NEAR((polyline[2] - v[2]).norm(), 0.0, 1e-9) << "the path does not go through Y";
  EXPECT_NEAR(result.path->length_m, 0.2 + 2.0 * std::sqrt(4.09) + 4.0 + 2.0, 1e-9);
}

// The same two branches with Y avoided (a waypoint path execution found blocked): the search
// takes the long branch; with both branches' middle vertices avoided no goal is reachable.
TEST(PathSearchTest, AvoidedVerticesAreNotUsed) {
  const std::vector<Vector3d> v = {
      {0.0, 0.0, 1.0}, {0.05, 6.0, 1.0}, {-0.3, 2.0, 1.0}, {0.0, 4.0, 1.0}, {0.0, 8.0, 1.0}};
  Submaps submaps;
  submaps.Add(0, Pose4Dof(Vector3d(1, 2, 0), -0.5), v, {{0, 1}, {1, 3}, {0, 2}, {2, 3}, {3, 4}});
  PathSearchConfig config;
  config.start_max_distance_m = 0.5;
  const WallsView view;
  const PathSearch search(config, SkeletonsIn(submaps.skeletons), submaps.poses, submaps.index,
                          view);
  const std::vector<Vector3d> goal = {{0.0, 10.0, 1.0}};
  // 0.4 m from Y, inside avoid_radius_m (0.5 m); 2 m and more from every other vertex.
  const std::vector<Vector3d> avoid_y = {v[2] + Vector3d(0.0, 0.0, 0.4)};
  const PathSearchResult around = search.FindPath({0.0, -0.2, 1.0}, {1, goal}, avoid_y);
  ASSERT_TRUE(around.ok()) << around.reason;
  const std::vector<Vector3d> polyline = PolylineO(*around.path, submaps.poses);
  ASSERT_EQ(polyline.size(), 6u);  // start, S, P, T, U, goal point
  EXPECT_NEAR((polyline[2] - v[1]).norm(), 0.0, 1e-9) << "the path does not go through P";
  EXPECT_NEAR(around.path->length_m, 0.2 + std::sqrt(36.0025) + std::sqrt(4.0025) + 4.0 + 2.0,
              1e-9);
  // Just outside the radius, Y is used again.
  const std::vector<Vector3d> beside_y = {v[2] + Vector3d(0.0, 0.0, 0.51)};
  const PathSearchResult short_way = search.FindPath({0.0, -0.2, 1.0}, {1, goal}, beside_y);
  ASSERT_TRUE(short_way.ok());
  EXPECT_NEAR(short_way.path->length_m, 0.2 + 2.0 * std::sqrt(4.09) + 4.0 + 2.0, 1e-9);
  const std::vector<Vector3d> both = {v[1], v[2]};
  const PathSearchResult none = search.FindPath({0.0, -0.2, 1.0}, {1, goal}, both);
  EXPECT_FALSE(none.ok());
  EXPECT_EQ(none.failure, PathFailure::kNoPath);
  // An avoided start vertex is not linked: the start has no other within reach.
  const std::vector<Vector3d> start_vertex = {v[0]};
  EXPECT_EQ(search.FindPath({0.0, -0.2, 1.0}, {1, goal}, start_vertex).failure,
            PathFailure::kNoStartVertex);
}

// Three submaps along the x axis of O, each a chain of vertices 1 m apart covering a third of
// the way, overlapping their neighbours; different yaws, so links are made between frames.
Submaps ThreeChains() {
  Submaps submaps;
  const double yaws[3] = {0.3, -1.2, 2.5};
  for (uint32_t s = 0; s < 3; ++s) {
    std::vector<Vector3d> vertices;
    Edges edges;
    for (int k = 0; k <= 5; ++k) {
      vertices.push_back(Vector3d(5.5 * s + k, 0.0, 1.0));
      if (k > 0) edges.emplace_back(k - 1, k);
    }
    submaps.Add(10 + s, Pose4Dof(Vector3d(5.5 * s + 2.0, 1.0, 0.2), yaws[s]), vertices, edges);
  }
  return submaps;
}

TEST(PathSearchTest, LinksSkeletonsOfOverlappingSubmapsAtQueryTime) {
  const Submaps submaps = ThreeChains();
  const WallsView view;
  const PathSearch search(PathSearchConfig{}, SkeletonsIn(submaps.skeletons), submaps.poses,
                          submaps.index, view);
  const std::vector<Vector3d> goal = {{17.0, 0.0, 1.0}};
  const PathSearchResult result = search.FindPath({-0.5, 0.0, 1.0}, {3, goal});
  ASSERT_TRUE(result.ok()) << result.reason;
  // Every point is on the x axis and the path is monotone: its length is the distance.
  EXPECT_NEAR(result.path->length_m, 17.5, 1e-9);
  std::vector<uint32_t> order;
  for (const AnchoredPoint& w : result.path->waypoints) {
    if (order.empty() || order.back() != w.submap_id) order.push_back(w.submap_id);
  }
  EXPECT_EQ(order, (std::vector<uint32_t>{10, 11, 12}));
  EXPECT_GE(result.stats.links, 2u);
  EXPECT_NEAR(Length(PolylineO(*result.path, submaps.poses)), 17.5, 1e-9);

  // A wall across the gap between submaps 11 and 12 (x in [10.6, 10.9]): no link crosses it.
  const WallsView walled({Wall({10.6, -5, -5}, {10.9, 5, 5})});
  const PathSearch blocked(PathSearchConfig{}, SkeletonsIn(submaps.skeletons), submaps.poses,
                           submaps.index, walled);
  const PathSearchResult none = blocked.FindPath({-0.5, 0.0, 1.0}, {3, goal});
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.failure, PathFailure::kNoPath);
  EXPECT_NE(none.reason.find("no goal is reachable"), std::string::npos) << none.reason;
}

TEST(PathSearchTest, MovingASubmapMovesItsWaypointsExactly) {
  const Submaps submaps = ThreeChains();
  const WallsView view;
  const PathSearch search(PathSearchConfig{}, SkeletonsIn(submaps.skeletons), submaps.poses,
                          submaps.index, view);
  const std::vector<Vector3d> goal = {{17.0, 0.0, 1.0}};
  const PathSearchResult result = search.FindPath({-0.5, 0.0, 1.0}, {3, goal});
  ASSERT_TRUE(result.ok()) << result.reason;
  const Result<std::vector<Vector3d>> before = ToOdometry(*result.path, submaps.poses);
  ASSERT_TRUE(before.ok());

  // A pose correction moves submap 11 by 0.7 m and turns it by 0.2 rad.
  std::map<uint32_t, Pose4Dof> moved = submaps.poses;
  const Pose4Dof correction(Vector3d(0.3, -0.6, 0.2), 0.2);
  moved[11] = correction * moved[11];
  const Result<std::vector<Vector3d>> after = ToOdometry(*result.path, moved);
  ASSERT_TRUE(after.ok());
  size_t moved_points = 0;
  for (size_t i = 0; i < result.path->waypoints.size(); ++i) {
    const AnchoredPoint& w = result.path->waypoints[i];
    if (w.submap_id == 11) {
      ++moved_points;
      EXPECT_EQ((*after)[i], moved[11] * w.p_M);
      EXPECT_LT(((*after)[i] - correction * (*before)[i]).norm(), 1e-12);
    } else {
      EXPECT_EQ((*after)[i], (*before)[i]);  // bit for bit
    }
  }
  EXPECT_GE(moved_points, 4u);

  // A pose table without the submap cannot place its waypoints.
  moved.erase(11);
  const Result<std::vector<Vector3d>> missing = ToOdometry(*result.path, moved);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.reason().find("submap 11"), std::string::npos) << missing.reason();
}

// A U: the left arm x = 0, y in [0, 8], across at y = 8, the right arm x = 6 back down; a wall
// between the arms up to y = 6.5.
struct UShape {
  Submaps submaps;
  WallsView view{{Wall({2.5, -5.0, -5.0}, {3.5, 6.5, 5.0})}};
  Vector3d start{0.0, -0.5, 1.0};
  // Behind the wall, 4.5 m from the start; seen only from the right arm.
  std::vector<Vector3d> behind_wall = {{4.5, 0.0, 1.0}, {4.5, 0.5, 1.0}};
  // Above the left arm, 10.5 m from the start.
  std::vector<Vector3d> up_left = {{-0.5, 10.0, 1.0}};

  explicit UShape(bool right_arm) {
    std::vector<Vector3d> vertices;
    Edges edges;
    const auto add = [&](const Vector3d& p) {
      if (!vertices.empty()) edges.emplace_back(vertices.size() - 1, vertices.size());
      vertices.push_back(p);
    };
    for (int y = 0; y <= 8; ++y) add({0.0, double(y), 1.0});
    for (int x = 1; x <= 6 && right_arm; ++x) add({double(x), 8.0, 1.0});
    for (int y = 7; y >= 0 && right_arm; --y) add({6.0, double(y), 1.0});
    submaps.Add(1, Pose4Dof(Vector3d(3.0, 4.0, 0.0), 0.8), vertices, edges);
  }
};

TEST(PathSearchTest, ClosestReachableGoalIsNotTheEuclideanClosestBehindAWall) {
  const UShape u(/*right_arm=*/true);
  const PathSearch search(PathSearchConfig{}, SkeletonsIn(u.submaps.skeletons), u.submaps.poses,
                          u.submaps.index, u.view);
  const std::vector<GoalRegion> goals = {{5, u.behind_wall}, {6, u.up_left}};
  ASSERT_LT((u.behind_wall[0] - u.start).norm(), (u.up_left[0] - u.start).norm());

  const PathSearchResult closest = search.FindClosestGoal(u.start, goals);
  ASSERT_TRUE(closest.ok()) << closest.reason;
  EXPECT_EQ(closest.path->goal_id, 6u);
  // start -> (0, 0) -> (0, 8) -> the goal point.
  const double up_left = 0.5 + 8.0 + std::hypot(0.5, 2.0);
  EXPECT_NEAR(closest.path->length_m, up_left, 1e-9);

  // The goal behind the wall alone is reached around the U: down the right arm to (6, 3), the
  // first vertex within 3 m of a goal point, then to (4.5, 0.5).
  const PathSearchResult around = search.FindPath(u.start, goals[0]);
  ASSERT_TRUE(around.ok()) << around.reason;
  const double around_u = 0.5 + 8.0 + 6.0 + 5.0 + std::hypot(1.5, 2.5);
  EXPECT_NEAR(around.path->length_m, around_u, 1e-9);
  const std::vector<Vector3d> polyline = PolylineO(*around.path, u.submaps.poses);
  EXPECT_NEAR((polyline.back() - u.behind_wall[1]).norm(), 0.0, 1e-9);
  EXPECT_NEAR((polyline[polyline.size() - 2] - Vector3d(6.0, 3.0, 1.0)).norm(), 0.0, 1e-9);
  // One search gives the minimum of the single-goal searches.
  EXPECT_NEAR(closest.path->length_m,
              std::min(around.path->length_m, search.FindPath(u.start, goals[1]).path->length_m),
              1e-12);
}

TEST(PathSearchTest, ClosestGoalsComeInOrderWithTheirTreeDistance) {
  const UShape u(/*right_arm=*/true);
  const PathSearch search(PathSearchConfig{}, SkeletonsIn(u.submaps.skeletons), u.submaps.poses,
                          u.submaps.index, u.view);
  const std::vector<GoalRegion> goals = {{5, u.behind_wall}, {6, u.up_left}};
  const ClosestGoals both = search.FindClosestGoals(u.start, goals, 5);
  ASSERT_EQ(both.failure, PathFailure::kNone) << both.reason;
  ASSERT_EQ(both.paths.size(), 2u);
  EXPECT_EQ(both.paths[0].goal_id, 6u);
  EXPECT_EQ(both.paths[1].goal_id, 5u);
  // The same paths as the single-goal searches.
  EXPECT_NEAR(both.paths[0].length_m, search.FindPath(u.start, goals[1]).path->length_m, 1e-12);
  EXPECT_NEAR(both.paths[1].length_m, search.FindPath(u.start, goals[0]).path->length_m, 1e-12);
  // Both run up the left arm to (0, 8), 8.5 m from the start; from there one turns off to the
  // goal above the arm and the other goes round the U.
  const double up_left = std::hypot(0.5, 2.0);
  const double round = 6.0 + 5.0 + std::hypot(1.5, 2.5);
  ASSERT_EQ(both.tree_distance_m.size(), 2u);
  EXPECT_NEAR(both.tree_distance_m[0][1], up_left + round, 1e-9);
  EXPECT_EQ(both.tree_distance_m[1][0], both.tree_distance_m[0][1]);
  EXPECT_EQ(both.tree_distance_m[0][0], 0.0);
  // One goal asked for: the closest alone.
  const ClosestGoals one = search.FindClosestGoals(u.start, goals, 1);
  ASSERT_EQ(one.paths.size(), 1u);
  EXPECT_EQ(one.paths[0].goal_id, 6u);
  // Without the right arm only the goal above the left one is reachable, and that is no failure.
  const UShape left(/*right_arm=*/false);
  const PathSearch left_search(PathSearchConfig{}, SkeletonsIn(left.submaps.skeletons),
                               left.submaps.poses, left.submaps.index, left.view);
  const ClosestGoals reachable = left_search.FindClosestGoals(left.start, goals, 5);
  ASSERT_EQ(reachable.failure, PathFailure::kNone) << reachable.reason;
  ASSERT_EQ(reachable.paths.size(), 1u);
  EXPECT_EQ(reachable.paths[0].goal_id, 6u);
  const std::vector<GoalRegion> hidden = {{5, left.behind_wall}};
  EXPECT_EQ(left_search.FindClosestGoals(left.start, hidden, 5).failure, PathFailure::kNoPath);
}

// A frontier whose near end hides behind a wall corner: the 20 points nearest to every vertex
// are hidden, one farther point within reach is visible (the maze seed-1 case, where only the
// nearest four were tried and the mission ended with the frontier left).
TEST(PathSearchTest, AGoalWhoseNearestPointsAreHiddenIsReachedThroughAFartherOne) {
  Submaps submaps;
  submaps.Add(1, Pose4Dof(Vector3d(0.5, 0.0, 0.0), 0.3),
              {{0.0, 0.0, 1.0}, {1.0, 0.0, 1.0}, {2.0, 0.0, 1.0}}, {{0, 1}, {1, 2}});
  const WallsView view({Wall({2.9, -0.6, 0.0}, {3.1, 0.6, 2.0})});
  std::vector<Vector3d> frontier;
  for (double y : {-0.4, -0.2, 0.0, 0.2, 0.4}) {
    for (double z : {0.6, 0.8, 1.0, 1.2}) frontier.push_back({3.5, y, z});
  }
  const Vector3d seen(3.5, 1.5, 1.0);
  frontier.push_back(seen);
  const Vector3d start(0.0, 0.0, 1.0);
  for (const Vector3d& v : {Vector3d(0, 0, 1), Vector3d(1, 0, 1), Vector3d(2, 0, 1)}) {
    for (size_t i = 0; i + 1 < frontier.size(); ++i) {
      ASSERT_FALSE(view.Visible(v, frontier[i]));
      ASSERT_LT((frontier[i] - v).norm(), (seen - v).norm());
    }
  }
  ASSERT_TRUE(view.Visible({2, 0, 1}, seen));

  const PathSearch search(PathSearchConfig{}, SkeletonsIn(submaps.skeletons), submaps.poses,
                          submaps.index, view);
  const PathSearchResult found = search.FindPath(start, {3, frontier});
  ASSERT_TRUE(found.ok()) << found.reason;
  const std::vector<Vector3d> polyline = PolylineO(*found.path, submaps.poses);
  EXPECT_NEAR((polyline.back() - seen).norm(), 0.0, 1e-9);
  // From (1, 0, 1), 2.9 m from the seen point and the first vertex within reach of it.
  EXPECT_NEAR(found.path->length_m, 1.0 + std::hypot(2.5, 1.5), 1e-9);

  // Trying only the nearest four points, as before, finds none visible.
  PathSearchConfig nearest_four;
  nearest_four.goal_max_checks = 4;
  nearest_four.goal_check_spacing_m = 0.0;
  const PathSearch old(nearest_four, SkeletonsIn(submaps.skeletons), submaps.poses, submaps.index,
                       view);
  EXPECT_EQ(old.FindPath(start, {3, frontier}).failure, PathFailure::kNoPath);
}

TEST(PathSearchTest, UnreachableGoalFailsWithAReason) {
  const UShape u(/*right_arm=*/false);
  const PathSearch search(PathSearchConfig{}, SkeletonsIn(u.submaps.skeletons), u.submaps.poses,
                          u.submaps.index, u.view);
  const PathSearchResult none = search.FindPath(u.start, {5, u.behind_wall});
  ASSERT_FALSE(none.ok());
  EXPECT_FALSE(none.path.has_value());
  EXPECT_EQ(none.failure, PathFailure::kNoPath);
  EXPECT_NE(none.reason.find("no goal is reachable"), std::string::npos) << none.reason;
  EXPECT_EQ(none.stats.expanded, 1u + 9u);  // the start and every vertex of the left arm

  // With a reachable one among the goals, that one is found.
  const std::vector<GoalRegion> goals = {{5, u.behind_wall}, {6, u.up_left}};
  const PathSearchResult other = search.FindClosestGoal(u.start, goals);
  ASSERT_TRUE(other.ok()) << other.reason;
  EXPECT_EQ(other.path->goal_id, 6u);

  // No goals at all.
  const PathSearchResult nothing = search.FindClosestGoal(u.start, {});
  EXPECT_EQ(nothing.failure, PathFailure::kNoGoals);
  EXPECT_FALSE(nothing.reason.empty());
}

// Overlapping submaps hold copies of the same corridor. A link to a copy that is already reached
// as cheaply costs no view check: the tunnels' "no goal is reachable" searches expanded 51 k
// vertices of 226 submaps and checked 815 k links, of which 44 k could lower a cost.
TEST(PathSearchTest, LinksThatCannotLowerACostAreNotChecked) {
  Submaps submaps;
  constexpr int kVertices = 12;
  for (uint32_t s = 0; s < 2; ++s) {
    std::vector<Vector3d> vertices;
    Edges edges;
    for (int k = 0; k < kVertices; ++k) {
      vertices.push_back(Vector3d(k, 0.0, 1.0));
      if (k > 0) edges.emplace_back(k - 1, k);
    }
    submaps.Add(20 + s, Pose4Dof(Vector3d(0.5 + s, -0.5, 0.0), 0.4 * s), vertices, edges);
  }
  const WallsView view;
  PathSearchConfig config;
  config.start_max_distance_m = 0.5;
  const PathSearch search(config, SkeletonsIn(submaps.skeletons), submaps.poses, submaps.index,
                          view);
  const std::vector<Vector3d> far_away = {{100.0, 0.0, 1.0}};
  const PathSearchResult none = search.FindPath({0.0, 0.0, 1.0}, {1, far_away});
  ASSERT_EQ(none.failure, PathFailure::kNoPath) << none.reason;
  // Each copy's vertex k lies at k from the start either way. A link is checked only to a
  // vertex not reached yet, at most one per vertex of the copies; without the rule every
  // expanded vertex checked its three nearest in the other copy unless they were settled.
  EXPECT_EQ(none.stats.start_vertices, 2u);
  EXPECT_EQ(none.stats.expanded, 1u + 2u * kVertices);
  EXPECT_LE(none.stats.links, static_cast<size_t>(kVertices));
  EXPECT_EQ(view.segment_calls, none.stats.start_vertices + none.stats.links);
}

TEST(PathSearchTest, NoStartVertexAndIterationLimitAreReported) {
  const GridGraph grid(11, 8, Vector3d(0.0, 0.0, 1.0));
  Submaps submaps;
  submaps.Add(0, Pose4Dof(Vector3d(0.0, 0.0, 0.0), 0.0), grid.vertices_O, grid.edges);
  const std::vector<Vector3d> goal = {{10.0, 7.0, 1.5}};

  // Far from every vertex.
  const WallsView open;
  const PathSearch search(PathSearchConfig{}, SkeletonsIn(submaps.skeletons), submaps.poses,
                          submaps.index, open);
  const PathSearchResult far = search.FindPath({-10.0, -10.0, 1.0}, {0, goal});
  EXPECT_EQ(far.failure, PathFailure::kNoStartVertex);
  EXPECT_NE(far.reason.find("no skeleton vertex within 3"), std::string::npos) << far.reason;

  // Near vertices, but boxed in by walls.
  const WallsView boxed(
      {Wall({-0.5, -0.5, 0.0}, {0.5, 0.5, 0.9}), Wall({-0.5, -0.5, 1.1}, {0.5, 0.5, 2.0})});
  const PathSearch walled(PathSearchConfig{}, SkeletonsIn(submaps.skeletons), submaps.poses,
                          submaps.index, boxed);
  PathSearchResult inside = walled.FindPath({0.0, 0.0, 1.0}, {0, goal});
  EXPECT_EQ(inside.failure, PathFailure::kNoStartVertex);
  EXPECT_NE(inside.reason.find("vertices of 1 submaps checked"), std::string::npos)
      << inside.reason;

  PathSearchConfig config;
  config.max_iterations = 5;
  const PathSearch limited(config, SkeletonsIn(submaps.skeletons), submaps.poses, submaps.index,
                           open);
  const PathSearchResult limit = limited.FindPath({0.0, 0.0, 1.0}, {0, goal});
  EXPECT_EQ(limit.failure, PathFailure::kIterationLimit);
  EXPECT_EQ(limit.stats.expanded, 5u);
  EXPECT_NE(limit.reason.find("within 5 expansions"), std::string::npos) << limit.reason;
}

// A hall 2 m high with the skeleton at mid-height (1 m from floor and ceiling): a robot standing
// 0.3 m above it is 0.7 m from the ceiling, inside the 0.9 m robot radius but clear of the 0.6 m
// start radius. Its links are judged at the start radius; the vertices' own links at the robot's.
TEST(PathSearchTest, TheStartIsLinkedAtTheStartRadius) {
  const GridGraph grid(11, 8, Vector3d(0.0, 0.0, 1.0));
  Submaps submaps;
  submaps.Add(0, Pose4Dof(Vector3d(0.0, 0.0, 0.0), 0.0), grid.vertices_O, grid.edges);
  const std::vector<Vector3d> goal = {{10.0, 7.0, 1.5}};
  const WallsView hall(
      {Wall({-5.0, -5.0, -1.0}, {15.0, 15.0, 0.0}), Wall({-5.0, -5.0, 2.0}, {15.0, 15.0, 3.0})});
  const Vector3d high(0.5, 0.5, 1.3);

  PathSearchConfig config;
  ASSERT_EQ(config.robot_radius_m, 0.9);
  ASSERT_EQ(config.start_radius_m, 0.6);
  const PathSearch search(config, SkeletonsIn(submaps.skeletons), submaps.poses, submaps.index,
                          hall);
  const PathSearchResult found = search.FindPath(high, {0, goal});
  ASSERT_TRUE(found.ok()) << found.reason;
  EXPECT_EQ(found.path->start_O, high);

  config.start_radius_m = config.robot_radius_m;
  const PathSearch strict(config, SkeletonsIn(submaps.skeletons), submaps.poses, submaps.index,
                          hall);
  const PathSearchResult none = strict.FindPath(high, {0, goal});
  EXPECT_EQ(none.failure, PathFailure::kNoStartVertex) << none.reason;
  // At mid-height the start links at the robot radius too.
  EXPECT_TRUE(strict.FindPath({0.5, 0.5, 1.0}, {0, goal}).ok());
}

TEST(PathSearchTest, VerifiedSkeletonEdgesAvoidObstaclesTheViewKnows) {
  // A - B directly (4 m) or through C (2 x sqrt(20) m); the view has a wall across A - B.
  const std::vector<Vector3d> v = {{0, 0, 1}, {4, 0, 1}, {2, 4, 1}};
  Submaps submaps;
  submaps.Add(0, Pose4Dof(Vector3d(0.5, 0.5, 0.0), 1.0), v, {{0, 1}, {0, 2}, {2, 1}});
  const WallsView view({Wall({1.9, -1.0, 0.0}, {2.1, 1.0, 2.0})});
  const std::vector<Vector3d> goal = {{5, 0, 1}};
  PathSearchConfig config;
  config.start_max_distance_m = 0.5;
  const PathSearch trusting(config, SkeletonsIn(submaps.skeletons), submaps.poses, submaps.index,
                            view);
  const PathSearchResult direct = trusting.FindPath({-0.2, 0, 1}, {0, goal});
  ASSERT_TRUE(direct.ok()) << direct.reason;
  EXPECT_NEAR(direct.path->length_m, 0.2 + 4.0 + 1.0, 1e-9);

  config.verify_skeleton_edges = true;
  const PathSearch verifying(config, SkeletonsIn(submaps.skeletons), submaps.poses, submaps.index,
                             view);
  const PathSearchResult detour = verifying.FindPath({-0.2, 0, 1}, {0, goal});
  ASSERT_TRUE(detour.ok()) << detour.reason;
  EXPECT_NEAR(detour.path->length_m, 0.2 + 2.0 * std::sqrt(20.0) + 1.0, 1e-9);
}

TEST(PathSearchDeathTest, InconsistentInputsAbort) {
  Submaps submaps;
  submaps.Add(0, Pose4Dof(), {{0, 0, 1}, {1, 0, 1}}, {{0, 1}}, /*radius_m=*/1.0);
  const WallsView view;
  const std::vector<Vector3d> goal = {{2, 0, 1}};
  // Built for a smaller robot than the search's.
  PathSearchConfig large;
  large.robot_radius_m = 1.1;
  const PathSearch search(large, SkeletonsIn(submaps.skeletons), submaps.poses, submaps.index,
                          view);
  EXPECT_DEATH((void)search.FindPath({0, 0, 1}, {0, goal}), "built for radius 1 m, below");
  // Indexed with a skeleton but no pose.
  std::map<uint32_t, Pose4Dof> no_poses;
  const PathSearch unposed(PathSearchConfig{}, SkeletonsIn(submaps.skeletons), no_poses,
                           submaps.index, view);
  EXPECT_DEATH((void)unposed.FindPath({0, 0, 1}, {0, goal}), "has a skeleton but no pose");
  // A goal without points.
  PathSearchConfig small;
  small.robot_radius_m = 1.0;
  const PathSearch ok(small, SkeletonsIn(submaps.skeletons), submaps.poses, submaps.index, view);
  EXPECT_DEATH((void)ok.FindPath({0, 0, 1}, {9, {}}), "goal 9 has no points");
  // Invalid config.
  PathSearchConfig bad;
  bad.max_iterations = 0;
  EXPECT_DEATH(
      (void)PathSearch(bad, SkeletonsIn(submaps.skeletons), submaps.poses, submaps.index, view),
      "max_iterations");
}

TEST(PathSearchTest, ConfigValidationNamesFieldAndBound) {
  EXPECT_TRUE(ValidateConfig(PathSearchConfig{}).ok());
  PathSearchConfig config;
  config.linking_max_distance_m = -3.0;
  config.goal_max_checks = 0;
  config.goal_check_spacing_m = -0.5;
  config.start_radius_m = 1.0;  // above the robot radius
  const ConfigErrors errors = ValidateConfig(config, "path_search");
  ASSERT_EQ(errors.errors().size(), 4u) << errors.ToString();
  EXPECT_EQ(errors.errors()[0].path, "path_search.start_radius_m");
  EXPECT_NE(errors.errors()[0].message.find("<= robot_radius_m"), std::string::npos);
  EXPECT_EQ(errors.errors()[1].path, "path_search.linking_max_distance_m");
  EXPECT_EQ(errors.errors()[1].message, "-3: must be finite and > 0");
  EXPECT_EQ(errors.errors()[2].path, "path_search.goal_max_checks");
  EXPECT_EQ(errors.errors()[3].path, "path_search.goal_check_spacing_m");
}

// --- Real skeletons: an L-shaped corridor seen by two submaps, one turned by 90 degrees.

// The global map as one ESDF in O: traversable under the conservative policy, visible when the
// line meets no occupied voxel.
class EsdfView : public TraversabilityView {
 public:
  explicit EsdfView(const voxel::EsdfLayer& esdf_O) : esdf_O_(esdf_O) {}
  bool SegmentTraversable(const Vector3d& a_O, const Vector3d& b_O,
                          double radius_m) const override {
    return voxel::IsSegmentTraversable(esdf_O_, a_O, b_O, radius_m,
                                       voxel::UnknownSpace::kConservative);
  }
  bool Visible(const Vector3d& a_O, const Vector3d& b_O) const override {
    return !voxel::FirstHit(esdf_O_, a_O, b_O, voxel::UnknownSpace::kOptimistic).has_value();
  }

 private:
  const voxel::EsdfLayer& esdf_O_;
};

TEST(PathSearchTest, RealSkeletonsOfTwoSubmapsAroundACorner) {
  // 2.6 m wide, 3 m tall: along x for 10 m, then along y for 10 m.
  const auto free = [](const Vector3i& v) {
    const bool z = v.z() >= 0 && v.z() < 15;
    const bool leg_x = v.x() >= 0 && v.x() < 50 && v.y() >= 0 && v.y() < 13;
    const bool leg_y = v.x() >= 37 && v.x() < 50 && v.y() >= 0 && v.y() < 50;
    return z && (leg_x || leg_y);
  };
  const auto state = [&](const Vector3i& v) -> std::optional<double> {
    if (free(v)) return 0.3;
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (free(v + Vector3i(dx, dy, dz))) return 0.0;
        }
      }
    }
    return std::nullopt;
  };
  // Submap 0 saw y < 16 (the x leg and the corner), frame M0 = O shifted by (-1, -2, 0) m;
  // submap 1 saw x >= 30 (the corner and the y leg), M1 turned by 90 degrees: a voxel d of O
  // relative to its origin is voxel (d.y, -d.x - 1, d.z) of M1, so centres map to centres.
  const Vector3i offset0(-5, -10, 0);
  const Vector3i offset1(45, 5, 0);
  voxel::TsdfLayer world{voxel::LayerConfig{}};
  voxel::TsdfLayer tsdf0{voxel::LayerConfig{}};
  voxel::TsdfLayer tsdf1{voxel::LayerConfig{}};
  for (int z = -1; z <= 15; ++z) {
    for (int y = -1; y <= 50; ++y) {
      for (int x = -1; x <= 50; ++x) {
        const Vector3i v(x, y, z);
        const std::optional<double> d = state(v);
        if (!d) continue;
        test::SetVoxel(world, v, test::Observed(*d));
        if (y < 16) test::SetVoxel(tsdf0, v - offset0, test::Observed(*d));
        const Vector3i r = v - offset1;
        if (x >= 30) {
          test::SetVoxel(tsdf1, Vector3i(r.y(), -r.x() - 1, r.z()), test::Observed(*d));
        }
      }
    }
  }
  const voxel::EsdfLayer world_esdf = test::MakeEsdf(world);
  const voxel::EsdfLayer esdf0 = test::MakeEsdf(tsdf0);
  const voxel::EsdfLayer esdf1 = test::MakeEsdf(tsdf1);
  const double vs = 0.2;
  const Pose4Dof T_O_M0(offset0.cast<double>() * vs, 0.0);
  const Pose4Dof T_O_M1(offset1.cast<double>() * vs, std::numbers::pi / 2.0);

  const SkeletonConfig skeleton_config;
  Submaps submaps;
  submaps.AddGraph(0, T_O_M0, BuildSkeleton(esdf0, skeleton_config), tsdf0.SortedBlocks());
  submaps.AddGraph(1, T_O_M1, BuildSkeleton(esdf1, skeleton_config), tsdf1.SortedBlocks());
  ASSERT_GT(submaps.skeletons.at(0).num_vertices(), 5u);
  ASSERT_GT(submaps.skeletons.at(1).num_vertices(), 5u);

  const EsdfView view(world_esdf);
  const PathSearch search(PathSearchConfig{}, SkeletonsIn(submaps.skeletons), submaps.poses,
                          submaps.index, view);
  // From the start of the x leg to the end wall's free row of the y leg.
  const Vector3d start(2.5, 1.3, 1.5);
  std::vector<Vector3d> goal_points;
  for (int x = 37; x < 50; ++x) goal_points.push_back(Vector3d((x + 0.5) * vs, 9.9, 1.5));
  const PathSearchResult result = search.FindPath(start, {1, goal_points});
  ASSERT_TRUE(result.ok()) << result.reason;
  const GlobalPath& path = *result.path;
  std::set<uint32_t> used;
  for (const AnchoredPoint& w : path.waypoints) used.insert(w.submap_id);
  EXPECT_EQ(used, (std::set<uint32_t>{0, 1}));

  // Every leg but the last is traversable in the global map; the last one is in sight.
  const std::vector<Vector3d> polyline = PolylineO(path, submaps.poses);
  for (size_t i = 1; i + 1 < polyline.size(); ++i) {
    EXPECT_TRUE(voxel::IsSegmentTraversable(world_esdf, polyline[i - 1], polyline[i],
                                            PathSearchConfig{}.robot_radius_m,
                                            voxel::UnknownSpace::kConservative))
        << "leg " << i << ": " << polyline[i - 1].transpose() << " -> " << polyline[i].transpose();
  }
  EXPECT_TRUE(view.Visible(polyline[polyline.size() - 2], polyline.back()));
  EXPECT_NEAR(Length(polyline), path.length_m, 1e-9);
  // Along the centre lines: 6.2 m to the corner's centre (8.7, 1.3), 7.2 m up to where the
  // vertices end (y = 8.5), then about 1.4 m to the goal row; corners may be cut a little.
  const double centre_lines = 6.2 + 7.2 + 1.4;
  EXPECT_GT(path.length_m, (goal_points.back() - start).norm());
  EXPECT_LT(path.length_m, 1.05 * centre_lines);

  // The same search with the frontier service's view of the global map, the two submaps'
  // clearances at their poses (no world ESDF): it links them around the corner too, and every
  // leg it accepts is traversable in the world.
  std::map<uint32_t, SubmapClearance> clearances;
  clearances.emplace(0, SubmapClearance(esdf0));
  clearances.emplace(1, SubmapClearance(esdf1));
  const SubmapsView submaps_view(clearances, submaps.poses, submaps.index, submaps.grid);
  const PathSearch service_search(PathSearchConfig{}, SkeletonsIn(submaps.skeletons), submaps.poses,
                                  submaps.index, submaps_view);
  const PathSearchResult service = service_search.FindPath(start, {1, goal_points});
  ASSERT_TRUE(service.ok()) << service.reason;
  const std::vector<Vector3d> service_polyline = PolylineO(*service.path, submaps.poses);
  for (size_t i = 1; i + 1 < service_polyline.size(); ++i) {
    EXPECT_TRUE(voxel::IsSegmentTraversable(world_esdf, service_polyline[i - 1],
                                            service_polyline[i], PathSearchConfig{}.robot_radius_m,
                                            voxel::UnknownSpace::kConservative))
        << "leg " << i;
  }
  EXPECT_LT(service.path->length_m, 1.05 * centre_lines);
  std::cout << "L corridor, 2 submaps: " << submaps.skeletons.at(0).num_vertices() << " + "
            << submaps.skeletons.at(1).num_vertices() << " vertices, path " << path.length_m
            << " m (centre lines " << centre_lines << " m), " << path.waypoints.size()
            << " waypoints, " << result.stats.expanded << " expansions, " << result.stats.links
            << " links, " << result.stats.view_checks << " view checks" << std::endl;
}

// The real thing: the submaps the sliding window cut during 36 s of the maze route, their
// skeletons linked at query time, and a path from where the robot is back to where it started.
TEST(PathSearchTest, MazeFlightSubmapsCarryAPathBackToTheStart) {
  sliding_window::SlidingWindow window(sliding_window::test::WindowConfig("time"));
  std::vector<voxel::Submap> cuts;
  std::vector<Vector3d> route_O;
  ASSERT_NO_FATAL_FAILURE(sliding_window::test::FlyMazeRoute(36.0, [&](const auto& scan) {
    ASSERT_TRUE(window.AddScan(scan.stamp, scan.T_O_S, scan.points_S).ok());
    route_O.push_back(scan.T_O_S.translation());
    if (std::optional<voxel::Submap> cut = window.CutSubmapIfDue(scan.stamp)) {
      cuts.push_back(std::move(*cut));
    }
  }));
  ASSERT_GE(cuts.size(), 5u);

  Submaps submaps;
  std::map<uint32_t, voxel::EsdfLayer> esdfs;
  std::map<uint32_t, SubmapClearance> clearances;
  size_t vertices = 0;
  for (const voxel::Submap& submap : cuts) {
    const voxel::EsdfLayer& esdf =
        esdfs.emplace(submap.id, test::MakeEsdf(submap.tsdf)).first->second;
    clearances.emplace(submap.id, SubmapClearance(esdf));
    SkeletonGraph skeleton = BuildSkeleton(esdf, SkeletonConfig{});
    vertices += skeleton.num_vertices();
    submaps.AddGraph(submap.id, submap.T_O_M, std::move(skeleton), submap.tsdf.SortedBlocks());
  }
  // The global map as the frontier service sees it: the submaps' clearances at their poses.
  const SubmapsView view(clearances, submaps.poses, submaps.index, submaps.grid);
  const PathSearch search(PathSearchConfig{}, SkeletonsIn(submaps.skeletons), submaps.poses,
                          submaps.index, view);

  // The goal: the free voxel centres within 1 m of the route's start, as the first submap saw
  // them.
  const voxel::EsdfLayer& first = esdfs.at(cuts.front().id);
  const Pose4Dof& T_O_M0 = cuts.front().T_O_M;
  std::vector<Vector3d> goal_points;
  for (const voxel::BlockIndex& b : first.SortedBlocks()) {
    const voxel::EsdfBlock& block = *first.Find(b);
    for (int32_t i = 0; i < first.grid().voxels_per_block(); ++i) {
      const Vector3d p_O =
          T_O_M0 * first.grid().Center(first.grid().GlobalOf(b, first.grid().Unlinear(i)));
      if (block.at(i).state == voxel::VoxelState::kFree && (p_O - route_O.front()).norm() <= 1.0) {
        goal_points.push_back(p_O);
      }
    }
  }
  ASSERT_FALSE(goal_points.empty());
  const PathSearchResult result = search.FindPath(route_O.back(), {0, goal_points});
  ASSERT_TRUE(result.ok()) << result.reason;
  const GlobalPath& path = *result.path;
  std::set<uint32_t> used;
  for (const AnchoredPoint& w : path.waypoints) used.insert(w.submap_id);
  EXPECT_GE(used.size(), 3u);
  const std::vector<Vector3d> polyline = PolylineO(path, submaps.poses);
  for (size_t i = 1; i + 1 < polyline.size(); ++i) {
    EXPECT_TRUE(
        view.SegmentTraversable(polyline[i - 1], polyline[i], PathSearchConfig{}.robot_radius_m))
        << "leg " << i;
  }
  // No longer than the way the robot flew (the skeleton may cut corners the route took).
  const double flown = Length(route_O);
  EXPECT_GT(path.length_m, (route_O.back() - route_O.front()).norm());
  EXPECT_LT(path.length_m, flown + 1.0);
  std::cout << "maze flight: " << cuts.size() << " submaps, " << vertices
            << " skeleton vertices; path " << path.length_m << " m over " << used.size()
            << " submaps (flown " << flown << " m, straight "
            << (route_O.back() - route_O.front()).norm() << " m), " << path.waypoints.size()
            << " waypoints, " << result.stats.expanded << " expansions, " << result.stats.links
            << " links, " << result.stats.view_checks << " view checks" << std::endl;
}

}  // namespace
}  // namespace glocal::frontiers
