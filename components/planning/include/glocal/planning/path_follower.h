#pragma once

// Flying a global path (reference §8.4, issue 7): the frontier service's waypoints, anchored to
// submaps and re-resolved with the newest submap poses at every step so that they follow pose
// corrections, or points fixed in the odometry frame (backtracking along the own trajectory).
//
// Each update first repairs the waypoints the window holds but sees too close to an obstacle for
// the radius: a skeleton vertex that a drifted submap placed beside a wall (under moderate drift
// the window saw such vertices 0.0-0.9 m from a wall in the maze's corridors) is moved, for this
// update, to the point of largest window clearance within repair_distance_m
// (SafestNearby). The window is drift-free around the robot, so it knows where the corridor is.
// Then it drops the waypoints the robot reached and shortens the path: the target is the
// farthest remaining waypoint that a straight segment from the robot reaches through space the
// sliding window knows to be free (MapQuery::SegmentTraversable). If none is, the target is the
// next waypoint that nothing the window knows blocks (SegmentTraversableOptimistic: the window
// no longer holds most of the way back, and fills in ahead of the robot), passing over blocked
// ones; failing that, the same at the smaller squeeze radius (a narrow place). If every
// remaining waypoint is blocked, the window is searched for a way to them (FindDetour); failing
// that, the path is blocked and the caller replans.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "glocal/common/config.h"
#include "glocal/common/transform.h"
#include "glocal/planning/map_query.h"

namespace glocal::planning {

struct PathFollowerConfig {
  // Radius the path's segments are checked with in the window (maze 0.8 m, tunnels 1.1 m; the
  // global search plans at the larger global radius; see LocalPlannerConfig on the values).
  double robot_radius_m = 0.8;
  // Where no waypoint is in reach at robot_radius_m, the next one in reach at this radius is
  // flown to (a narrow place: a 2.5 m corridor's centre clears about 1.0 m in the window, just
  // below what a segment at 0.8 m needs; the body's radius is 0.3 m). At most robot_radius_m;
  // keep the collision guard's radius at or below it.
  double squeeze_radius_m = 0.6;
  // A waypoint this close is reached.
  double arrival_radius_m = 0.3;
  // A waypoint the window sees closer to an obstacle than robot_radius_m plus a voxel is moved up
  // to this far to where the window's clearance is largest (0: never).
  double repair_distance_m = 0.6;
  // Where every remaining waypoint is blocked, the window is searched for a way (FindDetour, at
  // the squeeze radius) to within detour_reach_m of one of them, and the path flies it instead
  // of the blocked part; at most max_detours a path, each at most detour_max_expansions voxels.
  // 0 m: never (the caller replans).
  double detour_reach_m = 1.5;
  int32_t detour_max_expansions = 20000;
  int32_t max_detours = 4;

  template <class V>
  void VisitFields(V& v) {
    v("robot_radius_m", robot_radius_m, "radius path segments are checked with in the window");
    v("squeeze_radius_m", squeeze_radius_m,
      "radius for narrow places where nothing is in reach at robot_radius_m");
    v("arrival_radius_m", arrival_radius_m, "a waypoint this close is reached");
    v("repair_distance_m", repair_distance_m,
      "a waypoint too close to an obstacle in the window is moved up to this far (0: never)");
    v("detour_reach_m", detour_reach_m,
      "where every waypoint is blocked, the window is searched for a way to within this of one "
      "(0: never)");
    v("detour_max_expansions", detour_max_expansions, "voxels a detour search expands at most");
    v("max_detours", max_detours, "detours a path takes at most");
  }
  void Validate(ConfigErrors& e) const;
};

struct PathWaypoint {
  std::optional<uint32_t> submap_id;  // set: p is in that submap's frame M; else in O
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  bool detour = false;  // a detour's point (in O, found free in the window): never repaired
};

enum class FollowState {
  kFlying,   // fly to target_O
  kArrived,  // every waypoint reached
  kBlocked,  // the next waypoint cannot be reached: replan
  kLost,     // a waypoint's submap has no pose: replan
};

struct FollowDecision {
  FollowState state = FollowState::kFlying;
  Eigen::Vector3d target_O = Eigen::Vector3d::Zero();
  // Flying: the target's waypoint, blocked: the first blocked one, where its submap puts it
  // (target_O may have been repaired away from it); else the robot.
  Eigen::Vector3d waypoint_O = Eigen::Vector3d::Zero();
  // Flying: the waypoints after the target, as target_O is (resolved, repaired): the way on.
  std::vector<Eigen::Vector3d> beyond_O = {};
  std::string reason;              // why, when blocked or lost
  size_t repaired = 0;             // waypoints moved away from an obstacle in this update
  bool squeezed = false;           // the target is in reach only at the squeeze radius
  bool detoured = false;           // a detour replaced the blocked part of the path in this update
  uint64_t detour_expansions = 0;  // voxels the detour searches of this update expanded
};

class PathFollower {
 public:
  // The config must be valid (aborts otherwise).
  PathFollower(const PathFollowerConfig& config, std::vector<PathWaypoint> waypoints);

  FollowDecision Update(const Eigen::Vector3d& robot_O,
                        const std::map<uint32_t, Pose4Dof>& submap_poses, const MapQuery& map);

  size_t remaining() const { return waypoints_.size(); }
  // Waypoints skipped by shortening so far.
  size_t skipped() const { return skipped_; }
  // Detours taken so far.
  int32_t detours() const { return detours_; }

 private:
  FollowDecision Blocked(const Eigen::Vector3d& robot_O,
                         const std::vector<Eigen::Vector3d>& points_O,
                         const std::vector<Eigen::Vector3d>& resolved_O, size_t first,
                         size_t repaired, const std::map<uint32_t, Pose4Dof>& submap_poses,
                         const MapQuery& map);

  PathFollowerConfig config_;
  std::vector<PathWaypoint> waypoints_;  // the ones not reached yet, in order
  size_t skipped_ = 0;
  int32_t detours_ = 0;
};

}  // namespace glocal::planning
