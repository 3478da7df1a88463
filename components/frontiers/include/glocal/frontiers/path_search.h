#pragma once

// Global paths over the submaps' skeletons (paper §"Global Planning", reference §8.2-8.3), with
// the original's bugs fixed: the relaxation keeps the *smaller* cost, the open set is a binary
// heap, start vertices enter with f = g + h, and every position is compared in the odometry
// frame O at the submaps' current poses (the original's virtual goal edge used a vertex in its
// submap's frame).
//
// The search is A* over nodes (submap id, vertex index) plus a start node and one node per goal
// region:
//   start -> vertex   vertices of the submaps the spatial index lists near the start, within
//                     start_max_distance_m, nearest first, whose straight segment from the start
//                     is traversable in the view at start_radius_m (at most max_start_vertices);
//   vertex -> vertex  the skeleton's edges (checked in the submap's own ESDF when it was built;
//                     re-checked in the view if verify_skeleton_edges), and links made at query
//                     time to the nearest vertices of the other submaps the index lists there,
//                     within linking_max_distance_m, whose segment is traversable in the view;
//   vertex -> goal    a goal region is reached from a vertex when one of its points lies within
//                     goal_reach_distance_m and is visible from the vertex (TraversabilityView::
//                     Visible); the cost is the distance to the nearest such point.
// Costs are Euclidean lengths in O. The heuristic is the distance to the nearest goal region's
// bounding sphere, which is consistent, so goal nodes are settled in order of path length: the
// first one settled is the closest reachable goal, and a goal whose Euclidean distance from the
// start exceeds the best path length is never expanded. One search answers "the closest of many
// goals" (FindClosestGoal); FindPath is the same search with one goal; FindClosestGoals carries
// it on to the next goals (the consistent heuristic keeps every settled node optimal).
//
// Cost per search: O(E log E) heap operations over the edges and links met, plus the view's
// checks (start candidates, links, goal points), each O(segment length / sampling). A link or a
// goal point is checked only where it would lower the cost of the node it reaches: overlapping
// submaps' copies of a corridor are mostly reached more cheaply already (tunnels, a search over
// 51 k vertices of 226 submaps: 815 k link checks without this rule, 44 k with it).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "glocal/common/config.h"
#include "glocal/common/result.h"
#include "glocal/common/transform.h"
#include "glocal/frontiers/skeleton.h"
#include "glocal/voxel/spatial_index.h"

namespace glocal::frontiers {

// What the search needs to know about the global map, in O. The frontier service implements it
// with the sliding window and the submaps; tests use fakes.
class TraversabilityView {
 public:
  virtual ~TraversabilityView() = default;
  // A sphere of radius_m can move along the straight segment from a_O to b_O.
  virtual bool SegmentTraversable(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O,
                                  double radius_m) const = 0;
  // No observed obstacle lies on the segment from a_O to b_O: a sensor at a_O would see b_O.
  // Goal points are frontier voxels, unknown themselves, so unknown space must not block this.
  virtual bool Visible(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O) const = 0;
};

// The skeleton of a submap, or nullptr if it has none (yet). The graph must stay valid and
// unchanged while a search runs.
using SkeletonLookup = std::function<const SkeletonGraph*(uint32_t id)>;
// A lookup into a map; the map must outlive the lookup.
SkeletonLookup SkeletonsIn(const std::map<uint32_t, SkeletonGraph>& skeletons);

// A region to reach, e.g. a frontier cluster: at least one point (an invariant; aborts).
struct GoalRegion {
  uint32_t id = 0;
  std::span<const Eigen::Vector3d> points_O;  // not owned; valid during the search
};

// A point attached to a submap: it follows the submap when the pose graph moves it.
struct AnchoredPoint {
  uint32_t submap_id = 0;
  Eigen::Vector3d p_M = Eigen::Vector3d::Zero();
};

struct GlobalPath {
  // Where the search started, in O (not anchored: the robot is there now).
  Eigen::Vector3d start_O = Eigen::Vector3d::Zero();
  // The skeleton vertices in order (at least one), then the goal point reached, anchored in the
  // submap of the last vertex.
  std::vector<AnchoredPoint> waypoints;
  uint32_t goal_id = 0;
  // From the start through the waypoints, at the poses of the search.
  double length_m = 0.0;
};

enum class PathFailure {
  kNone,
  kNoGoals,         // nothing to search for
  kNoStartVertex,   // no skeleton vertex near the start is reachable by a straight segment
  kNoPath,          // the search ran out of nodes: no goal is reachable
  kIterationLimit,  // max_iterations expansions without settling a goal
};

struct PathSearchStats {
  size_t expanded = 0;        // nodes settled
  size_t start_vertices = 0;  // start links accepted
  size_t links = 0;           // inter-submap links accepted
  size_t view_checks = 0;     // calls to the view
};

struct PathSearchResult {
  std::optional<GlobalPath> path;  // set exactly when failure is kNone
  PathFailure failure = PathFailure::kNone;
  std::string reason;  // empty on success
  PathSearchStats stats;
  bool ok() const { return path.has_value(); }
};

// Several goals from one search (FindClosestGoals).
struct ClosestGoals {
  std::vector<GlobalPath> paths;  // closest first; empty exactly when failure is set
  // tree_distance_m[i][j]: from goal i's point back to the deepest node its path shares with
  // goal j's and on to goal j's point, along the search's tree of shortest paths. A path over
  // the same graph, so at least their shortest distance; equal to it where the corridors
  // between them have no loops.
  std::vector<std::vector<double>> tree_distance_m;
  PathFailure failure = PathFailure::kNone;
  std::string reason;  // empty on success
  PathSearchStats stats;
};

struct PathSearchConfig {
  // The robot's radius in the global map (maze 0.9 m, tunnels 1.2 m; the original's 1.1 / 1.4 m
  // on surface distances, see planning::LocalPlannerConfig): links and re-checked edges clear
  // it; every skeleton must have been built with at least this radius.
  double robot_radius_m = 0.9;
  // The radius the start's links clear (at most robot_radius_m; maze 0.6 m, tunnels 0.8 m: the
  // path follower's squeeze radius). The robot stands at the start, and the follower flies the
  // link under the sliding window's checks, so the global map only needs to show it open. At
  // robot_radius_m the start itself had to clear it, and in the maze's 3 m high corridors that
  // holds only within about 0.35 m of mid-height: in 10 of the 12 failed starts of 5 runs at
  // moderate drift (each a backtrack: 5 m flown back, local planning, a new request) the robot
  // stood 0.43-0.82 m above or below it. At 0.6 m: 6 failed starts instead of 12, 18 s of
  // backtracking instead of 61 s, t90 373 -> 364 s (same 5 runs).
  double start_radius_m = 0.6;
  double start_max_distance_m = 3.0;
  int32_t max_start_vertices = 20;
  double linking_max_distance_m = 3.0;
  // Per expanded vertex: the nearest vertices tried in each other submap, how many other
  // submaps, and how many links in all (the original's 3 / 20 / 30).
  int32_t linking_num_nearest = 3;
  int32_t linking_max_submaps = 20;
  int32_t linking_max_links = 30;
  double goal_reach_distance_m = 3.0;
  // Per expanded vertex and goal: how many of the goal's points within reach are tried for
  // visibility, nearest first, skipping points closer than goal_check_spacing_m to one found
  // hidden (so the tries spread over the goal instead of one hidden clump).
  int32_t goal_max_checks = 16;
  double goal_check_spacing_m = 0.5;
  // Expansions before the search gives up (the original's A* stopped at 6000 / 10000 on much
  // sparser graphs).
  int32_t max_iterations = 100000;
  // Also check every skeleton edge in the view when it is used (the original did, at a view
  // query per edge). Off by default: the edge was checked at the robot radius in its submap's
  // own ESDF, which is locally consistent; path execution re-checks in the sliding window.
  bool verify_skeleton_edges = false;
  // Vertices this close to a point the request asks to avoid are not used. A blocked waypoint
  // is a vertex; its own submap's next vertices lie 1 m or more along the corridor, and another
  // submap's copy of the corridor, aligned, about a corridor's half width away.
  double avoid_radius_m = 0.5;

  template <class V>
  void VisitFields(V& v) {
    v("robot_radius_m", robot_radius_m, "radius checked for links and edges");
    v("start_radius_m", start_radius_m, "radius checked for the start's links");
    v("start_max_distance_m", start_max_distance_m,
      "vertices this close to the start may be linked to it");
    v("max_start_vertices", max_start_vertices, "most vertices the start is linked to");
    v("linking_max_distance_m", linking_max_distance_m,
      "longest link between vertices of different submaps");
    v("linking_num_nearest", linking_num_nearest,
      "nearest vertices of each other submap tried per expanded vertex");
    v("linking_max_submaps", linking_max_submaps, "other submaps tried per expanded vertex");
    v("linking_max_links", linking_max_links, "most links accepted per expanded vertex");
    v("goal_reach_distance_m", goal_reach_distance_m,
      "a goal is reached from a vertex that sees one of its points this close");
    v("goal_max_checks", goal_max_checks,
      "points of a goal checked for visibility per expanded vertex");
    v("goal_check_spacing_m", goal_check_spacing_m,
      "a goal point this close to one found hidden is not checked");
    v("max_iterations", max_iterations, "expansions before the search gives up");
    v("verify_skeleton_edges", verify_skeleton_edges,
      "also check skeleton edges in the global map when they are used");
    v("avoid_radius_m", avoid_radius_m,
      "vertices this close to a point a request asks to avoid are not used");
  }
  void Validate(ConfigErrors& e) const;
};

// The waypoints in O at the given poses (the goal point last), so a submap moved by a pose
// correction moves its waypoints. Fails, naming it, if a waypoint's submap has no pose.
Result<std::vector<Eigen::Vector3d>> ToOdometry(const GlobalPath& path,
                                                const std::map<uint32_t, Pose4Dof>& poses);

class PathSearch {
 public:
  // The config must be valid (aborts otherwise). The pose table (T_O_M per submap), the index,
  // the view and whatever the lookup reads are referenced, not copied, and must outlive the
  // search. A submap the index lists with a skeleton must have a pose, and its skeleton's
  // radius must be at least the config's unless verify_skeleton_edges (aborts otherwise).
  PathSearch(const PathSearchConfig& config, SkeletonLookup skeletons,
             const std::map<uint32_t, Pose4Dof>& poses, const voxel::SpatialIndex& index,
             const TraversabilityView& view);

  // Every search skips the skeleton vertices within avoid_radius_m of a point of avoid_O (in O,
  // finite; aborts otherwise): where path execution found a waypoint blocked in the sliding
  // window (a vertex that a drifted submap put inside a wall), so the next answer goes around.

  // A shortest path from start_O to the goal region.
  PathSearchResult FindPath(const Eigen::Vector3d& start_O, const GoalRegion& goal,
                            std::span<const Eigen::Vector3d> avoid_O = {}) const;
  // A shortest path from start_O to the closest reachable of the goal regions, in one search.
  PathSearchResult FindClosestGoal(const Eigen::Vector3d& start_O,
                                   std::span<const GoalRegion> goals,
                                   std::span<const Eigen::Vector3d> avoid_O = {}) const;
  // The same search carried on until max_goals (>= 1) goals are settled or none is left: the
  // reachable goals closest first, each with its shortest path. Fails only if none is reached.
  ClosestGoals FindClosestGoals(const Eigen::Vector3d& start_O, std::span<const GoalRegion> goals,
                                size_t max_goals,
                                std::span<const Eigen::Vector3d> avoid_O = {}) const;

  const PathSearchConfig& config() const { return config_; }

 private:
  class Search;

  PathSearchConfig config_;
  SkeletonLookup skeletons_;
  const std::map<uint32_t, Pose4Dof>& poses_;
  const voxel::SpatialIndex& index_;
  const TraversabilityView& view_;
};

}  // namespace glocal::frontiers
