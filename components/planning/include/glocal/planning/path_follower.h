#pragma once

// Flying a global path (reference §8.4, issue 7): the frontier service's waypoints, anchored to
// submaps and re-resolved with the newest submap poses at every step so that they follow pose
// corrections, or points fixed in the odometry frame (backtracking along the own trajectory).
//
// Each update drops the waypoints the robot reached, then shortens the path: the target is the
// farthest remaining waypoint that a straight segment from the robot reaches through space the
// sliding window knows to be free (MapQuery::SegmentTraversable). If none is, the target is the
// next waypoint that nothing the window knows blocks (SegmentTraversableOptimistic: the window
// no longer holds most of the way back, and fills in ahead of the robot), passing over blocked
// ones (a skeleton vertex a drifted submap placed close to a wall); if every remaining waypoint
// is blocked, so is the path, and the caller replans.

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
  // A waypoint this close is reached.
  double arrival_radius_m = 0.3;

  template <class V>
  void VisitFields(V& v) {
    v("robot_radius_m", robot_radius_m, "radius path segments are checked with in the window");
    v("arrival_radius_m", arrival_radius_m, "a waypoint this close is reached");
  }
  void Validate(ConfigErrors& e) const;
};

struct PathWaypoint {
  std::optional<uint32_t> submap_id;  // set: p is in that submap's frame M; else in O
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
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
  std::string reason;  // why, when blocked or lost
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

 private:
  PathFollowerConfig config_;
  std::vector<PathWaypoint> waypoints_;  // the ones not reached yet, in order
  size_t skipped_ = 0;
};

}  // namespace glocal::planning
