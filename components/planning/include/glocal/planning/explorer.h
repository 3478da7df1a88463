#pragma once

// The exploration planner's state machine (paper §"Planning", reference §6.5, §8.2, §8.4, §9),
// stepped once per control step with what the robot knows; it returns the command to fly and,
// when it needs one, a request for a global path. No DDS: the planning node feeds it.
//
//   local     the local planner (LocalPlanner with LidarGain) expands every step; on reaching
//             a target it drops blocked edges, recomputes the gains and flies to the best
//             root child. When no viewpoint sees significant unknown volume it asks for the
//             closest reachable frontier.
//   awaiting  holds position until the frontier service answers, for at most await_budget_s;
//             a slower answer is awaited on the move, back along the own trajectory (re-asks
//             after path_response_timeout_s; in lockstep the service answers within a step).
//   global    flies the answer's anchored waypoints (PathFollower); on arrival, or after
//             max_replans blocked replans, local planning resumes at the robot. An answer whose
//             path end sees little for the way there may be deferred (defer_small_frontiers): the
//             next request excludes its frontier, until no other is reachable.
//   backtrack no frontier is reachable, or no skeleton near the robot to start a path from:
//             flies back along its own trajectory (towards older, finished submaps) to the
//             first point backtrack_distance_m away in a straight line, then plans locally
//             again. Walked length would not do: a robot that went back and forth walks it
//             without getting anywhere (tunnels, seed 9: four backtracks of 2-5 s each).
//   finished  the service says no frontier is left: the map is complete; or max_unreachable
//             answers in a row found no path to any frontier (or 4 x max_unreachable could not
//             start one), after backtracking and local planning between them: what is left
//             cannot be reached at the robot's radius (complete() tells the two apart). Hold.
//             An answer to a request that avoided blocked waypoints does not count: it drops
//             them instead, since they may be what cut the way. Frontiers that global paths
//             were given up on max_goal_failures times are excluded from the requests, so the
//             end comes with them unreached (not complete()).
//
// A collision guard runs every step (>= 10 Hz at the 0.1 s control step): if the window sees an
// obstacle on the line to the current target, the robot stops at the safest nearby point and
// local planning restarts there.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "glocal/common/config.h"
#include "glocal/common/time.h"
#include "glocal/common/transform.h"
#include "glocal/planning/flight_view.h"
#include "glocal/planning/lidar_gain.h"
#include "glocal/planning/local_planner.h"
#include "glocal/planning/map_query.h"
#include "glocal/planning/path_follower.h"
#include "glocal/sensing/lidar.h"

namespace glocal::planning {

struct ExplorerConfig {
  LocalPlannerConfig local;
  GainConfig gain;
  // The sensor the gains model (the simulator's lidar by default; a real robot's here).
  sensing::LidarConfig lidar;
  PathFollowerConfig follower;
  double speed_mps = 1.0;
  // Unknown space this close to the robot is the lidar's blind zone, not an obstacle.
  double clearing_radius_m = 1.1;
  // A target is reached this close and within this yaw, or after reach_timeout_s plus the
  // distance at the set-off over the speed. 180 degrees: the position alone. The lidar sees all
  // round, so a viewpoint's yaw only tilts its view (the mount's pitch); turning on the spot
  // for it cost about 60 s of every 450 s up to 90 % coverage in the maze, so the robot turns
  // while it flies on instead.
  double reached_distance_m = 0.3;
  double reached_yaw_deg = 180.0;
  double reach_timeout_s = 2.0;
  // Local planning updates edges and gains this close to the current viewpoint (and within
  // handover_yaw_deg of its yaw) and, if the best next viewpoint continues the flight (not a
  // reversal, turning by at most handover_max_turn_deg, and the chord from the robot to it
  // traversable in the window at the local radius, since flying on cuts the corner), flies on to
  // it instead of braking to a stop. Everything else is decided at the viewpoint. 0 m: always
  // stop at the viewpoint. Keep it above the vehicle's stopping distance (speed^2 / 2 accel,
  // 0.5 m at 1 m/s and 1 m/s^2) so that the turn stays short of the viewpoint.
  double handover_distance_m = 0.6;
  double handover_yaw_deg = 180.0;
  double handover_max_turn_deg = 120.0;
  // Local planning gives up on a graph this many steps old without any target, and expands at
  // least this many steps after a reset before it may call itself exhausted.
  int32_t min_local_steps = 10;
  // Before reversing along the edge it came by, the local planner expands this long more,
  // holding still. The original's 2 s held the maze's robot 22-38 s a mission (11-19 reversals);
  // 0.5 s took moderate drift's t90 from 413 +- 29 s to 373 +- 32 s (5 seeds), where 0 s gave
  // 397 +- 39 s: some reconsideration still pays.
  double reconsideration_s = 0.5;
  double path_response_timeout_s = 2.0;
  // A search that takes longer than this in mission time (in real-time mode a busy service's
  // step; under the lockstep clock the answer comes a step or two after the request) is waited
  // for on the move, back along the own trajectory as when backtracking, not hovering.
  double await_budget_s = 1.0;
  int32_t max_replans = 3;
  double backtrack_distance_m = 5.0;  // maze 5, tunnels 25
  double trajectory_spacing_m = 0.5;
  int32_t max_unreachable = 5;
  // A waypoint path following finds blocked (or too steep to fly blind) is sent with every
  // later request for the path search to avoid, until a path is flown to its end; at most this
  // many, the oldest dropped first. Without them a vertex that a drifted submap put inside a wall
  // drew the same blocked path again and again (tunnels, seed 2, moderate drift: 474 replans
  // between 1000 s and 1860 s at 92.2 % coverage).
  int32_t max_avoided = 64;
  // A frontier whose global paths were given up this many times (blocked, or too steep to fly
  // blind, max_replans + 1 times in a row) is excluded from every later request: the frontier
  // service skips each frontier with a voxel within exclude_radius_m of the goal point of those
  // paths (anchored to its submap, so it follows corrections), as FUEL drops frontiers it fails to
  // reach. 0: never. A submap that the pose graph leaves metres off shows free space where there is
  // rock, and the unknown space beyond it is a frontier no path reaches (maze, moderate drift, seed
  // 1: submaps 41 and 42, 3 m and 9 degrees off, held the last frontier; the robot tried it from
  // 1000 s until the 1800 s limit at 96.9 % coverage).
  int32_t max_goal_failures = 3;
  double exclude_radius_m = 1.5;
  // A found path is not flown when its end (the skeleton vertex that sees the frontier) sees
  // little unknown volume in the window and the local area for the way there (LidarGain at most
  // local.termination_gain_m3, or at most defer_m3_per_m per metre of the path): its frontier is
  // deferred, excluded from the requests like a given-up one, and the next closest is asked for.
  // When no other frontier is reachable the deferred ones are asked for again, and from then on
  // every frontier is flown to. Local planning leaves small frontiers behind, and flights to
  // them add little before t90 (maze, moderate drift, seed 8: at 70.6 s a 3.4 m path whose end
  // saw 0.0 m^3; deferring it took t90 from 530 s to 426 s). A path end outside the window and
  // the local area sees only unknown space: far frontiers are never deferred, and neither is a
  // near one behind a wall that the two no longer hold (seed 1: 23.8 m flown at 101 s to a
  // frontier of 160 voxels; the end was predicted to see 21.4 m^3, the visit added 0.1 %).
  // Off: one point's view does not tell what lies beyond. In the tunnels (moderate drift, seed
  // 1) frontiers deferred at 190 s and 295 s led on into whole branches, and t50 went from
  // 302 s to 603 s; in the maze, 10 seeds, t90 went from 399 +- 60 s to 381 +- 43 s.
  bool defer_small_frontiers = false;
  double defer_m3_per_m = 0.25;
  // The collision guard checks the line to the target with this radius (maze 0.6 m, tunnels
  // 0.8 m): at most the follower's squeeze radius, the smallest any flight is planned with.
  double guard_radius_m = 0.6;
  // Path following faces the way so that the lidar sees the line of flight at least this far
  // inside its vertical band (FlightView: climbing steeper than 7.5 degrees facing forward flies
  // blind), and turns on the spot first when it faces elsewhere and the window has not yet
  // observed the next view_lookahead_m of the path free at the guard radius (WayAheadObserved:
  // the clearing sphere does not count, the path runs on past the target). A surface h above
  // the line is seen from h / tan(margin) away: 0.8 m (the tunnels' guard radius) from 9.1 m at
  // 5 degrees, inside the 10.5 m range. Level flight faces the way (7.5 degrees inside the band)
  // at margins below 7.5. The lookahead covers the clearing sphere plus the stopping distance
  // (0.5 m at 1 m/s and 1 m/s^2).
  double view_margin_deg = 5.0;
  double view_lookahead_m = 2.0;

  template <class V>
  void VisitFields(V& v) {
    v("local", local, "the local planner");
    v("gain", gain, "the viewpoint gain model");
    v("lidar", lidar, "the sensor the gains model");
    v("follower", follower, "flying global paths");
    v("speed_mps", speed_mps, "commanded speed");
    v("clearing_radius_m", clearing_radius_m,
      "unknown space this close to the robot is not an obstacle (the lidar's blind zone)");
    v("reached_distance_m", reached_distance_m, "a target this close is reached");
    v("reached_yaw_deg", reached_yaw_deg, "... and within this yaw");
    v("reach_timeout_s", reach_timeout_s,
      "a target counts as reached after this plus the distance over the speed");
    v("handover_distance_m", handover_distance_m,
      "the next viewpoint is picked this close to the current one (0: stop at each)");
    v("handover_yaw_deg", handover_yaw_deg, "... and within this yaw of it");
    v("handover_max_turn_deg", handover_max_turn_deg,
      "a next edge turning more than this is taken only on arrival");
    v("min_local_steps", min_local_steps,
      "steps of expansion after a reset before local planning may end");
    v("reconsideration_s", reconsideration_s,
      "expansion time before the local planner reverses along its last edge");
    v("path_response_timeout_s", path_response_timeout_s,
      "a path request unanswered for this long is sent again");
    v("await_budget_s", await_budget_s,
      "hovering while awaiting a path at most this long, then backing along the trajectory");
    v("max_replans", max_replans, "replans of a blocked global path before planning locally");
    v("backtrack_distance_m", backtrack_distance_m,
      "when no frontier is reachable, the robot flies back along its trajectory until this far "
      "away (straight line)");
    v("trajectory_spacing_m", trajectory_spacing_m, "spacing of the remembered trajectory");
    v("max_unreachable", max_unreachable,
      "path answers in a row without a reachable frontier before exploration ends");
    v("max_avoided", max_avoided,
      "blocked waypoints requests ask the path search to avoid (the newest kept)");
    v("max_goal_failures", max_goal_failures,
      "global paths to a frontier given up before requests exclude it (0: never)");
    v("exclude_radius_m", exclude_radius_m,
      "an excluded frontier is every one with a voxel this close to a given-up goal");
    v("defer_small_frontiers", defer_small_frontiers,
      "a frontier whose path end sees little unknown volume for the way is visited when no "
      "other is reachable");
    v("defer_m3_per_m", defer_m3_per_m,
      "... little: at most termination_gain_m3 or this much per metre of the path");
    v("guard_radius_m", guard_radius_m, "radius of the collision guard's line check");
    v("view_margin_deg", view_margin_deg,
      "path following keeps the line of flight this far inside the lidar's vertical band");
    v("view_lookahead_m", view_lookahead_m,
      "... and turns on the spot first while this much of the path ahead is not observed free");
  }
  void Validate(ConfigErrors& e) const;
};

enum class ExplorerState { kLocal, kAwaitingPath, kGlobal, kBacktracking, kFinished };
const char* ToString(ExplorerState state);

// The frontier service's answer to a request (GlobalPathResponse without the wire).
struct PathAnswer {
  enum class Status { kFound, kNoFrontierLeft, kUnreachable, kNoStart, kRejected };
  uint64_t request_id = 0;
  Status status = Status::kRejected;
  std::string reason;
  std::vector<PathWaypoint> waypoints;
};

struct ExplorerInput {
  SimTime now;
  Pose4Dof T_O_B;  // odometry
  // The newest submap poses (for anchored waypoints).
  const std::map<uint32_t, Pose4Dof>* submap_poses = nullptr;
  // Answers that arrived since the last step (any order; stale ids are ignored).
  std::vector<PathAnswer> answers;
};

struct ExplorerOutput {
  Pose4Dof target_O;
  double max_speed_mps = 0.0;
  bool hold = false;
  // Ask the frontier service for the closest reachable frontier from the robot, with this id,
  // avoiding the skeleton vertices near these points (waypoints found blocked, in O).
  std::optional<uint64_t> request_id;
  std::vector<Eigen::Vector3d> avoid_O = {};
  // ... and skipping the frontiers with a voxel within exclude_radius_m of these (in O).
  std::vector<Eigen::Vector3d> exclude_O = {};
  double exclude_radius_m = 0.0;
  ExplorerState state = ExplorerState::kLocal;
  std::string reason;  // what it is doing, for the status message and the log
};

struct ExplorerStats {
  uint64_t local_targets = 0;
  uint64_t path_requests = 0;
  uint64_t paths_found = 0;
  uint64_t paths_unreachable = 0;
  uint64_t replans = 0;
  uint64_t backtracks = 0;
  uint64_t guard_stops = 0;
  uint64_t handovers = 0;           // local targets taken before the previous one was reached
  uint64_t waypoint_repairs = 0;    // path waypoints moved away from an obstacle (per update)
  uint64_t squeezed_steps = 0;      // path steps flown at the follower's squeeze radius
  uint64_t detours = 0;             // blocked path parts replaced by a way through the window
  uint64_t detour_expansions = 0;   // voxels the detour searches expanded
  uint64_t view_turns = 0;          // path steps spent turning on the spot to see the way
  uint64_t blind_paths = 0;         // paths given up: steeper than the lidar sees, not observed
  uint64_t avoided = 0;             // blocked waypoints added to the requests' avoid list
  uint64_t avoid_resets = 0;        // avoid lists dropped: the request found no path with them
  uint64_t goals_given_up = 0;      // global paths given up (blocked or blind after replans)
  uint64_t frontiers_excluded = 0;  // goals given up max_goal_failures times
  uint64_t frontiers_deferred = 0;  // paths not flown: their end sees little for the way
  uint64_t deferrals_ended = 0;     // deferred frontiers asked for again (none other reachable)
  uint64_t gain_evaluations = 0;
};

class Explorer {
 public:
  // The config must be valid (aborts otherwise).
  Explorer(const ExplorerConfig& config, uint64_t seed);

  // One control step. The map must hold the window around the robot (with its clearing
  // sphere set by the caller).
  ExplorerOutput Step(const ExplorerInput& input, const MapQuery& map);

  ExplorerState state() const { return state_; }
  // Finished with no frontier left (rather than with unreachable ones).
  bool complete() const { return complete_; }
  const ExplorerStats& stats() const { return stats_; }
  const LocalPlanner& local_planner() const { return local_; }

 private:
  struct Target {
    Pose4Dof pose_O;
    SimTime set_off;
    double distance_m = 0.0;
  };

  ExplorerOutput Local(const ExplorerInput& input, const MapQuery& map);
  ExplorerOutput Await(const ExplorerInput& input, const MapQuery& map);
  ExplorerOutput Follow(const ExplorerInput& input, const MapQuery& map);
  void Count(const FollowDecision& d);
  // Adds a blocked waypoint to the points requests ask to avoid.
  void Avoid(const Eigen::Vector3d& p_O);
  // Counts a failure against the goal of the path given up (goal_).
  void GiveUp(const ExplorerInput& input);
  // What a found path's end sees (unknown volume, m^3) and the path's length from the robot;
  // none if a waypoint's submap has no pose.
  struct PathWorth {
    double volume_m3 = 0.0;
    double length_m = 0.0;
  };
  std::optional<PathWorth> Worth(const std::vector<PathWaypoint>& flown, const ExplorerInput& input,
                                 const MapQuery& map) const;
  void ResetLocal(const Pose4Dof& T_O_B);
  ExplorerOutput Request(const ExplorerInput& input, const std::string& why);
  ExplorerOutput FlyTo(const Pose4Dof& target, const SimTime& now, const Pose4Dof& T_O_B,
                       std::string reason);
  // FlyTo for path following (d flying), at the yaw that lets the lidar see the line to the
  // target (FlightView). Where the current yaw does not see it and the window has not observed
  // the way ahead (WayAheadObserved), it turns on the spot to that yaw first, and where no yaw
  // sees the line (too steep) it does not fly: nullopt.
  std::optional<ExplorerOutput> FlyPath(const FollowDecision& d, const ExplorerInput& input,
                                        const MapQuery& map, std::string reason);
  // The window observed the next view_lookahead_m of the way free at the guard radius, clearing
  // sphere or not (MapQuery::SegmentObservedFree): along the path from p_O through the target
  // and the waypoints beyond it (stopping takes the robot past a short segment's end), from one
  // voxel out. The robot's own voxel is the sensor's, which projective integration does not
  // update while its centre lies outside the lidar's band.
  bool WayAheadObserved(const Eigen::Vector3d& p_O, const FollowDecision& d,
                        const MapQuery& map) const;
  ExplorerOutput Hold(const Pose4Dof& T_O_B, std::string reason) const;
  bool Reached(const Pose4Dof& T_O_B, const SimTime& now) const;
  bool NearlyReached(const Pose4Dof& T_O_B) const;
  // The next local target if the robot may fly on to it from the approach to target_.
  std::optional<LocalTarget> HandOver(const Pose4Dof& T_O_B, const MapQuery& map);
  std::vector<PathWaypoint> BacktrackWaypoints() const;
  void Remember(const Eigen::Vector3d& p_O);

  ExplorerConfig config_;
  LidarGain gain_;
  FlightView view_;
  LocalPlanner local_;
  ExplorerState state_ = ExplorerState::kLocal;
  std::optional<Target> target_;
  std::optional<LocalTarget> pending_reversal_;
  // Edges and gains were updated on the approach to target_ (the handover declined).
  bool approach_updated_ = false;
  SimTime reversal_since_;
  int32_t local_steps_ = 0;
  bool reset_pending_ = true;
  std::optional<PathFollower> follower_;
  uint64_t next_request_id_ = 1;
  uint64_t awaited_id_ = 0;
  SimTime requested_at_;
  bool awaited_avoids_ = false;  // the awaited request carried waypoints to avoid
  int32_t replans_ = 0;
  int32_t unreachable_in_a_row_ = 0;
  int32_t no_start_in_a_row_ = 0;
  bool complete_ = false;
  std::vector<Eigen::Vector3d> trajectory_O_;
  std::vector<Eigen::Vector3d> avoid_O_;  // blocked waypoints, oldest first
  std::optional<PathWaypoint> goal_;      // the frontier point the global path leads to
  struct FailedGoal {
    PathWaypoint goal;
    int32_t failures = 0;
  };
  std::vector<FailedGoal> failed_goals_;  // in the order of their first failure
  // Frontier points of paths not flown (defer_small_frontiers), until deferring ends.
  std::vector<PathWaypoint> deferred_goals_;
  bool deferring_ended_ = false;
  ExplorerStats stats_;
};

}  // namespace glocal::planning
