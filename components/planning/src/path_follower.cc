#include "glocal/planning/path_follower.h"

#include <cmath>
#include <iomanip>
#include <optional>
#include <sstream>
#include <string>
#include <utility>

#include "glocal/common/result.h"
#include "glocal/planning/window_search.h"

namespace glocal::planning {

void PathFollowerConfig::Validate(ConfigErrors& e) const {
  e.Check(std::isfinite(robot_radius_m) && robot_radius_m >= 0.0, "robot_radius_m", robot_radius_m,
          "must be finite and >= 0");
  e.Check(std::isfinite(arrival_radius_m) && arrival_radius_m > 0.0, "arrival_radius_m",
          arrival_radius_m, "must be finite and > 0");
  e.Check(std::isfinite(squeeze_radius_m) && squeeze_radius_m >= 0.0 &&
              squeeze_radius_m <= robot_radius_m,
          "squeeze_radius_m", squeeze_radius_m, "must be finite and in [0, robot_radius_m]");
  e.Check(std::isfinite(repair_distance_m) && repair_distance_m >= 0.0, "repair_distance_m",
          repair_distance_m, "must be finite and >= 0");
  e.Check(std::isfinite(detour_reach_m) && detour_reach_m >= 0.0, "detour_reach_m", detour_reach_m,
          "must be finite and >= 0");
  e.Check(detour_reach_m == 0.0 || squeeze_radius_m > 0.0, "squeeze_radius_m", squeeze_radius_m,
          "must be > 0 with detours (detour_reach_m > 0): detours clear it");
  e.Check(detour_max_expansions >= 1, "detour_max_expansions", detour_max_expansions,
          "must be >= 1");
  e.Check(max_detours >= 0, "max_detours", max_detours, "must be >= 0");
}

namespace {

// "(x, y, z), window distance d m" (or "unknown"), for the log.
std::string Describe(const Eigen::Vector3d& p, const MapQuery& map) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(2) << "(" << p.x() << ", " << p.y() << ", " << p.z()
      << "), window distance ";
  if (const std::optional<double> d = map.WindowDistance(p)) {
    out << *d << " m";
  } else {
    out << "unknown";
  }
  return out.str();
}

}  // namespace

PathFollower::PathFollower(const PathFollowerConfig& config, std::vector<PathWaypoint> waypoints)
    : config_(config), waypoints_(std::move(waypoints)) {
  const ConfigErrors errors = ValidateConfig(config_, "path_follower");
  if (!errors.ok()) Die("invalid PathFollowerConfig:\n" + errors.ToString());
}

FollowDecision PathFollower::Update(const Eigen::Vector3d& robot_O,
                                    const std::map<uint32_t, Pose4Dof>& submap_poses,
                                    const MapQuery& map) {
  std::vector<Eigen::Vector3d> points_O;
  points_O.reserve(waypoints_.size());
  for (const PathWaypoint& w : waypoints_) {
    if (!w.submap_id) {
      points_O.push_back(w.p);
      continue;
    }
    const auto pose = submap_poses.find(*w.submap_id);
    if (pose == submap_poses.end()) {
      return {.state = FollowState::kLost,
              .target_O = robot_O,
              .waypoint_O = robot_O,
              .reason = "waypoint submap " + std::to_string(*w.submap_id) + " has no pose"};
    }
    points_O.push_back(pose->second * w.p);
  }
  const std::vector<Eigen::Vector3d> resolved_O = points_O;  // before any repair
  size_t repaired = 0;
  if (config_.repair_distance_m > 0.0) {
    // A voxel to spare: a segment's end balls are inflated by up to a quarter voxel.
    const double repair_below = config_.robot_radius_m + map.grid().voxel_size();
    for (size_t i = 0; i < points_O.size(); ++i) {
      Eigen::Vector3d& p = points_O[i];
      if (!waypoints_[i].detour && map.WindowDistance(p) &&
          !map.SphereTraversable(p, repair_below)) {
        p = SafestNearby(map, p, config_.repair_distance_m);
        ++repaired;
      }
    }
  }
  size_t first = 0;
  while (first < points_O.size() &&
         (points_O[first] - robot_O).norm() <= config_.arrival_radius_m) {
    ++first;
  }
  if (first == points_O.size()) {
    waypoints_.clear();
    return {.state = FollowState::kArrived,
            .target_O = robot_O,
            .waypoint_O = robot_O,
            .reason = "",
            .repaired = repaired};
  }
  // Shortening: the farthest waypoint reachable through known free space.
  size_t target = first;
  for (size_t j = points_O.size(); j-- > first + 1;) {
    if (map.SegmentTraversable(robot_O, points_O[j], config_.robot_radius_m)) {
      target = j;
      break;
    }
  }
  bool squeezed = false;
  if (target == first) {
    // Nothing the window knows may be in the way; a waypoint that is blocked (a skeleton vertex
    // placed by a drifted submap close to a wall) is passed over for the next one that is not.
    // Where none is at the radius, the narrow place is passed at the squeeze radius.
    const auto next_in_reach = [&](double radius_m) {
      size_t j = first;
      while (j < points_O.size() &&
             !map.SegmentTraversableOptimistic(robot_O, points_O[j], radius_m)) {
        ++j;
      }
      return j;
    };
    target = next_in_reach(config_.robot_radius_m);
    if (target == points_O.size() && config_.squeeze_radius_m < config_.robot_radius_m) {
      target = next_in_reach(config_.squeeze_radius_m);
      squeezed = true;
    }
    if (target == points_O.size()) {
      return Blocked(robot_O, points_O, resolved_O, first, repaired, submap_poses, map);
    }
  }
  skipped_ += target - first;
  waypoints_.erase(waypoints_.begin(), waypoints_.begin() + static_cast<std::ptrdiff_t>(target));
  return {.state = FollowState::kFlying,
          .target_O = points_O[target],
          .waypoint_O = resolved_O[target],
          .beyond_O = {points_O.begin() + static_cast<std::ptrdiff_t>(target) + 1, points_O.end()},
          .reason = "",
          .repaired = repaired,
          .squeezed = squeezed};
}

FollowDecision PathFollower::Blocked(const Eigen::Vector3d& robot_O,
                                     const std::vector<Eigen::Vector3d>& points_O,
                                     const std::vector<Eigen::Vector3d>& resolved_O, size_t first,
                                     size_t repaired,
                                     const std::map<uint32_t, Pose4Dof>& submap_poses,
                                     const MapQuery& map) {
  uint64_t expansions = 0;
  if (config_.detour_reach_m > 0.0 && detours_ < config_.max_detours) {
    // Every remaining waypoint where its submap puts it, with the path's length on from it.
    std::vector<DetourGoal> goals(points_O.size() - first);
    for (size_t j = points_O.size(); j-- > first;) {
      const size_t k = j - first;
      goals[k].p_O = resolved_O[j];
      if (j + 1 < points_O.size()) {
        goals[k].cost_after_m =
            goals[k + 1].cost_after_m + (resolved_O[j + 1] - resolved_O[j]).norm();
      }
    }
    const DetourSearch search = FindDetour(map, robot_O, goals,
                                           {.radius_m = config_.squeeze_radius_m,
                                            .comfort_m = config_.robot_radius_m,
                                            .reach_m = config_.detour_reach_m,
                                            .max_expansions = config_.detour_max_expansions});
    expansions = search.expansions;
    if (search.detour) {
      // The detour, then the waypoint it reaches (flown to if it is in reach from there, else
      // passed by the next detour, which starts in its reach and is empty) and the rest.
      ++detours_;
      std::vector<PathWaypoint> waypoints;
      for (const Eigen::Vector3d& p : search.detour->points_O) {
        waypoints.push_back({.submap_id = std::nullopt, .p = p, .detour = true});
      }
      const size_t keep_from = first + search.detour->goal + (waypoints.empty() ? 1 : 0);
      waypoints.insert(waypoints.end(), waypoints_.begin() + static_cast<std::ptrdiff_t>(keep_from),
                       waypoints_.end());
      waypoints_ = std::move(waypoints);
      FollowDecision d = Update(robot_O, submap_poses, map);  // repairs (and counts) anew
      d.detoured = true;
      d.detour_expansions += expansions;
      return d;
    }
  }
  // Where and how close to an obstacle, for the log.
  const std::string why =
      "the window sees an obstacle on the way to every remaining waypoint (the next at " +
      Describe(points_O[first], map) + ", " + std::to_string(points_O.size() - first) +
      " left; the robot at " + Describe(robot_O, map) + ")";
  return {.state = FollowState::kBlocked,
          .target_O = points_O[first],
          .waypoint_O = resolved_O[first],
          .reason = why,
          .repaired = repaired,
          .detour_expansions = expansions};
}

}  // namespace glocal::planning
