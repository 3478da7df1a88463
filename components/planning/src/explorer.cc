#include "glocal/planning/explorer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <iomanip>
#include <iterator>
#include <numbers>
#include <sstream>
#include <utility>

#include "glocal/common/result.h"
#include "glocal/common/transform.h"

namespace glocal::planning {

namespace {

// The remembered trajectory is cut back to this many points (kilometres at the default spacing).
constexpr size_t kMaxTrajectoryPoints = 20000;

// Path following turns on the spot to see the way only while its yaw is farther than this from
// the one that sees it (where no yaw sees a steep line, the best one is as good as it gets).
constexpr double kViewYawToleranceRad = 5.0 * kDegToRad;

// The newest submap poses, or none.
const std::map<uint32_t, Pose4Dof>& PosesOf(const ExplorerInput& input) {
  static const std::map<uint32_t, Pose4Dof> kNoPoses;
  return input.submap_poses ? *input.submap_poses : kNoPoses;
}

// A found path ends with the frontier point itself, an unknown voxel the window cannot vouch for
// (flying to one under an unseen ceiling collided). The skeleton vertex before it sees it from
// within the goal reach: the flight ends there and local planning goes on.
std::vector<PathWaypoint> FlownPart(std::vector<PathWaypoint> waypoints) {
  if (waypoints.size() >= 2) waypoints.pop_back();
  return waypoints;
}

// Where the poses put an anchored point; none if its submap has no pose.
std::optional<Eigen::Vector3d> Resolve(const PathWaypoint& w,
                                       const std::map<uint32_t, Pose4Dof>& poses) {
  if (!w.submap_id) return w.p;
  const auto pose = poses.find(*w.submap_id);
  if (pose == poses.end()) return std::nullopt;
  return pose->second * w.p;
}

}  // namespace

void ExplorerConfig::Validate(ConfigErrors& e) const {
  const auto positive = [&](const char* name, double value) {
    e.Check(std::isfinite(value) && value > 0.0, name, value, "must be finite and > 0");
  };
  const auto non_negative = [&](const char* name, double value) {
    e.Check(std::isfinite(value) && value >= 0.0, name, value, "must be finite and >= 0");
  };
  positive("speed_mps", speed_mps);
  non_negative("clearing_radius_m", clearing_radius_m);
  positive("reached_distance_m", reached_distance_m);
  non_negative("reached_yaw_deg", reached_yaw_deg);
  non_negative("reach_timeout_s", reach_timeout_s);
  non_negative("handover_distance_m", handover_distance_m);
  non_negative("handover_yaw_deg", handover_yaw_deg);
  e.Check(std::isfinite(handover_max_turn_deg) && handover_max_turn_deg >= 0.0 &&
              handover_max_turn_deg <= 180.0,
          "handover_max_turn_deg", handover_max_turn_deg, "must be in [0, 180]");
  e.Check(min_local_steps >= 1, "min_local_steps", min_local_steps, "must be >= 1");
  non_negative("reconsideration_s", reconsideration_s);
  positive("path_response_timeout_s", path_response_timeout_s);
  non_negative("await_budget_s", await_budget_s);
  e.Check(max_replans >= 0, "max_replans", max_replans, "must be >= 0");
  non_negative("backtrack_distance_m", backtrack_distance_m);
  positive("trajectory_spacing_m", trajectory_spacing_m);
  e.Check(max_unreachable >= 1, "max_unreachable", max_unreachable, "must be >= 1");
  e.Check(max_avoided >= 0, "max_avoided", max_avoided, "must be >= 0");
  e.Check(max_goal_failures >= 0, "max_goal_failures", max_goal_failures, "must be >= 0");
  non_negative("exclude_radius_m", exclude_radius_m);
  non_negative("defer_m3_per_m", defer_m3_per_m);
  non_negative("guard_radius_m", guard_radius_m);
  e.Check(std::isfinite(view_margin_deg) && view_margin_deg >= 0.0 &&
              view_margin_deg < lidar.vertical_fov_deg / 2.0,
          "view_margin_deg", view_margin_deg, "must be in [0, lidar.vertical_fov_deg / 2)");
  non_negative("view_lookahead_m", view_lookahead_m);
  e.Check(guard_radius_m <= follower.squeeze_radius_m, "guard_radius_m", guard_radius_m,
          "must be <= follower.squeeze_radius_m, or the guard stops every flight through a "
          "narrow place");
}

const char* ToString(ExplorerState state) {
  switch (state) {
    case ExplorerState::kLocal:
      return "local";
    case ExplorerState::kAwaitingPath:
      return "awaiting_path";
    case ExplorerState::kGlobal:
      return "global";
    case ExplorerState::kBacktracking:
      return "backtracking";
    case ExplorerState::kFinished:
      return "finished";
  }
  return "unknown";
}

Explorer::Explorer(const ExplorerConfig& config, uint64_t seed)
    : config_(config),
      gain_(config.lidar, config.gain),
      view_(config.lidar, config.view_margin_deg),
      local_(config.local, seed) {
  const ConfigErrors errors = ValidateConfig(config_, "explorer");
  if (!errors.ok()) Die("invalid ExplorerConfig:\n" + errors.ToString());
}

void Explorer::Remember(const Eigen::Vector3d& p_O) {
  if (!trajectory_O_.empty() &&
      (p_O - trajectory_O_.back()).norm() < config_.trajectory_spacing_m) {
    return;
  }
  trajectory_O_.push_back(p_O);
  if (trajectory_O_.size() > kMaxTrajectoryPoints) {
    trajectory_O_.erase(
        trajectory_O_.begin(),
        trajectory_O_.begin() + static_cast<std::ptrdiff_t>(kMaxTrajectoryPoints / 2));
  }
}

std::vector<PathWaypoint> Explorer::BacktrackWaypoints() const {
  std::vector<PathWaypoint> out;
  if (trajectory_O_.empty()) return out;
  const Eigen::Vector3d& from = trajectory_O_.back();
  for (size_t i = trajectory_O_.size() - 1; i-- > 0;) {
    out.push_back({std::nullopt, trajectory_O_[i]});
    if ((trajectory_O_[i] - from).norm() >= config_.backtrack_distance_m) break;
  }
  return out;
}

void Explorer::ResetLocal(const Pose4Dof& T_O_B) {
  local_.Reset(T_O_B.position(), T_O_B.yaw());
  target_.reset();
  pending_reversal_.reset();
  approach_updated_ = false;
  local_steps_ = 0;
  reset_pending_ = false;
  state_ = ExplorerState::kLocal;
}

bool Explorer::Reached(const Pose4Dof& T_O_B, const SimTime& now) const {
  if (!target_) return true;
  const double distance = (target_->pose_O.position() - T_O_B.position()).norm();
  const double yaw = std::abs(WrapAngle(target_->pose_O.yaw() - T_O_B.yaw()));
  if (distance <= config_.reached_distance_m && yaw <= config_.reached_yaw_deg * kDegToRad) {
    return true;
  }
  const double timeout = config_.reach_timeout_s + target_->distance_m / config_.speed_mps;
  return (now - target_->set_off).seconds() > timeout;
}

std::optional<LocalTarget> Explorer::HandOver(const Pose4Dof& T_O_B, const MapQuery& map) {
  // Anything but flying on (asking for a path, holding to reconsider a reversal, holding while
  // expanding) is decided at the viewpoint itself, so the robot never stops between two.
  if (local_steps_ < config_.min_local_steps || local_.Exhausted(map.grid().voxel_size())) {
    return std::nullopt;
  }
  std::optional<LocalTarget> next = local_.NextTarget();
  if (!next || next->backtracks) return std::nullopt;
  const Eigen::Vector3d at = target_->pose_O.position();
  const Eigen::Vector3d in = at - T_O_B.position();
  const Eigen::Vector3d out = next->position_O - at;
  if (in.dot(out) < std::cos(config_.handover_max_turn_deg * kDegToRad) * in.norm() * out.norm()) {
    return std::nullopt;
  }
  // Flying on cuts the corner: the vehicle's path runs between the two edges and the chord from
  // here to the next viewpoint. With all three sides traversable at the local radius, no point
  // of that triangle is farther from a side than its inradius, which is below
  // handover_distance_m * sin(turn) / 2 (0.3 m at 0.6 m and 90 degrees).
  if (!map.SegmentTraversable(T_O_B.position(), next->position_O, config_.local.robot_radius_m)) {
    return std::nullopt;
  }
  return next;
}

bool Explorer::NearlyReached(const Pose4Dof& T_O_B) const {
  if (!target_) return false;
  const double distance = (target_->pose_O.position() - T_O_B.position()).norm();
  const double yaw = std::abs(WrapAngle(target_->pose_O.yaw() - T_O_B.yaw()));
  return distance <= config_.handover_distance_m && yaw <= config_.handover_yaw_deg * kDegToRad;
}

ExplorerOutput Explorer::FlyTo(const Pose4Dof& target, const SimTime& now, const Pose4Dof& T_O_B,
                               std::string reason) {
  if (!target_ || target_->pose_O.position() != target.position() ||
      target_->pose_O.yaw() != target.yaw()) {
    target_ = Target{target, now, (target.position() - T_O_B.position()).norm()};
  }
  return {.target_O = target,
          .max_speed_mps = config_.speed_mps,
          .hold = false,
          .request_id = std::nullopt,
          .state = state_,
          .reason = std::move(reason)};
}

bool Explorer::WayAheadObserved(const Eigen::Vector3d& p_O, const FollowDecision& d,
                                const MapQuery& map) const {
  const double skip = map.grid().voxel_size();
  double travelled = 0.0;  // along the way from p_O
  Eigen::Vector3d a = p_O;
  const auto observed_to = [&](const Eigen::Vector3d& b) {
    const double length = (b - a).norm();
    if (length < 1e-9) return true;
    const Eigen::Vector3d dir = (b - a) / length;
    const double from = std::clamp(skip - travelled, 0.0, length);
    const double to = std::min(length, config_.view_lookahead_m - travelled);
    const bool observed =
        to <= from || map.SegmentObservedFree(a + dir * from, a + dir * to, config_.guard_radius_m);
    travelled += length;
    a = b;
    return observed;
  };
  if (!observed_to(d.target_O)) return false;
  for (const Eigen::Vector3d& b : d.beyond_O) {
    if (travelled >= config_.view_lookahead_m) break;
    if (!observed_to(b)) return false;
  }
  return true;
}

std::optional<ExplorerOutput> Explorer::FlyPath(const FollowDecision& d, const ExplorerInput& input,
                                                const MapQuery& map, std::string reason) {
  const Eigen::Vector3d p = input.T_O_B.position();
  const Eigen::Vector3d way = d.target_O - p;
  const double yaw_now = input.T_O_B.yaw();
  if (way.norm() < 1e-6) {
    return FlyTo(Pose4Dof(d.target_O, yaw_now), input.now, input.T_O_B, reason);
  }
  const double yaw = view_.YawFor(way, yaw_now);
  if (!view_.Sees(yaw_now, way) && !WayAheadObserved(p, d, map)) {
    if (std::abs(WrapAngle(yaw - yaw_now)) > kViewYawToleranceRad) {
      ++stats_.view_turns;
      return FlyTo(Pose4Dof(p, yaw), input.now, input.T_O_B, reason + ", turning to see the way");
    }
    if (!view_.Sees(yaw, way)) return std::nullopt;
  }
  return FlyTo(Pose4Dof(d.target_O, yaw), input.now, input.T_O_B, std::move(reason));
}

ExplorerOutput Explorer::Hold(const Pose4Dof& T_O_B, std::string reason) const {
  return {.target_O = T_O_B,
          .max_speed_mps = config_.speed_mps,
          .hold = true,
          .request_id = std::nullopt,
          .state = state_,
          .reason = std::move(reason)};
}

ExplorerOutput Explorer::Request(const ExplorerInput& input, const std::string& why) {
  state_ = ExplorerState::kAwaitingPath;
  target_.reset();
  awaited_id_ = next_request_id_++;
  requested_at_ = input.now;
  awaited_avoids_ = !avoid_O_.empty();
  ++stats_.path_requests;
  ExplorerOutput out = Hold(input.T_O_B, "asking for the closest frontier: " + why);
  out.request_id = awaited_id_;
  out.avoid_O = avoid_O_;
  if (config_.max_goal_failures > 0) {
    for (const FailedGoal& f : failed_goals_) {
      if (f.failures < config_.max_goal_failures) continue;
      if (const std::optional<Eigen::Vector3d> p = Resolve(f.goal, PosesOf(input)))
        out.exclude_O.push_back(*p);
    }
  }
  for (const PathWaypoint& g : deferred_goals_) {
    if (const std::optional<Eigen::Vector3d> p = Resolve(g, PosesOf(input)))
      out.exclude_O.push_back(*p);
  }
  if (!out.exclude_O.empty()) out.exclude_radius_m = config_.exclude_radius_m;
  return out;
}

ExplorerOutput Explorer::Step(const ExplorerInput& input, const MapQuery& map) {
  Remember(input.T_O_B.position());
  if (reset_pending_) ResetLocal(input.T_O_B);

  // The collision guard: nothing the window knows may lie on the way to the target.
  const bool flying = target_ && state_ != ExplorerState::kFinished;
  if (flying && !map.SegmentTraversableOptimistic(
                    input.T_O_B.position(), target_->pose_O.position(), config_.guard_radius_m)) {
    ++stats_.guard_stops;
    const Eigen::Vector3d safe =
        SafestNearby(map, input.T_O_B.position(), 5 * map.grid().voxel_size());
    ResetLocal(Pose4Dof(safe, input.T_O_B.yaw()));
    follower_.reset();
    // Look back where the obstacle is not.
    return FlyTo(Pose4Dof(safe, WrapAngle(input.T_O_B.yaw() + std::numbers::pi)), input.now,
                 input.T_O_B, "collision guard: an obstacle on the way, stopped");
  }

  switch (state_) {
    case ExplorerState::kLocal:
      return Local(input, map);
    case ExplorerState::kAwaitingPath:
      return Await(input, map);
    case ExplorerState::kGlobal:
    case ExplorerState::kBacktracking:
      return Follow(input, map);
    case ExplorerState::kFinished:
      return Hold(input.T_O_B, complete_ ? "explored: no frontier left"
                                         : "explored: no reachable frontier left");
  }
  Die("explorer: unknown state");
}

ExplorerOutput Explorer::Local(const ExplorerInput& input, const MapQuery& map) {
  // Gains are evaluated on several threads (LocalPlanner::UpdateGains): counted atomically, added
  // to the stats when this step returns.
  struct Count {
    std::atomic<uint64_t> n{0};
    uint64_t& total;
    ~Count() { total += n.load(); }
  } evaluations{.total = stats_.gain_evaluations};
  const GainFunction gain = [&](const Eigen::Vector3d& p, double yaw) {
    evaluations.n.fetch_add(1, std::memory_order_relaxed);
    return gain_.Evaluate(map, p, yaw);
  };
  local_.Expand(map, gain);
  ++local_steps_;
  if (target_ && !Reached(input.T_O_B, input.now)) {
    if (!approach_updated_ && NearlyReached(input.T_O_B)) {
      // On the approach: what the window saw meanwhile changes edges and gains, and if the next
      // viewpoint is a plain continuation the robot flies on to it without stopping.
      approach_updated_ = true;
      local_.UpdateCollisions(map);
      local_.UpdateGains(gain);
      if (std::optional<LocalTarget> next = HandOver(input.T_O_B, map)) {
        approach_updated_ = false;
        local_.Advance(next->id);
        ++stats_.local_targets;
        ++stats_.handovers;
        return FlyTo(Pose4Dof(next->position_O, next->yaw), input.now, input.T_O_B,
                     "local: flying to a viewpoint");
      }
    }
    return FlyTo(target_->pose_O, input.now, input.T_O_B, "local: flying to a viewpoint");
  }
  if (target_) {
    // Arrived: what the window saw meanwhile changes edges and gains (unless that was done on
    // the approach).
    target_.reset();
    if (!approach_updated_) {
      local_.UpdateCollisions(map);
      local_.UpdateGains(gain);
    }
    approach_updated_ = false;
  }
  if (local_steps_ >= config_.min_local_steps && local_.Exhausted(map.grid().voxel_size())) {
    replans_ = 0;
    return Request(input, "no viewpoint sees significant unknown volume");
  }
  std::optional<LocalTarget> next = local_.NextTarget();
  if (!next) {
    if (local_steps_ >= config_.min_local_steps) {
      replans_ = 0;
      return Request(input, "the local graph has no viewpoint to fly to");
    }
    return Hold(input.T_O_B, "local: expanding");
  }
  if (next->backtracks) {
    // Reversing along the last edge: expand a while longer first, then go if it still wins.
    if (!pending_reversal_) {
      pending_reversal_ = next;
      reversal_since_ = input.now;
    }
    if ((input.now - reversal_since_).seconds() < config_.reconsideration_s) {
      return Hold(input.T_O_B, "local: reconsidering before going back");
    }
  }
  pending_reversal_.reset();
  local_.Advance(next->id);
  ++stats_.local_targets;
  return FlyTo(Pose4Dof(next->position_O, next->yaw), input.now, input.T_O_B,
               "local: flying to a viewpoint");
}

ExplorerOutput Explorer::Await(const ExplorerInput& input, const MapQuery& map) {
  for (const PathAnswer& a : input.answers) {
    if (a.request_id != awaited_id_) continue;
    switch (a.status) {
      case PathAnswer::Status::kFound: {
        ++stats_.paths_found;
        unreachable_in_a_row_ = 0;
        no_start_in_a_row_ = 0;
        std::vector<PathWaypoint> flown = FlownPart(a.waypoints);
        std::ostringstream found;
        found << std::fixed << std::setprecision(1) << "global: path found";
        if (const std::optional<PathWorth> worth = Worth(flown, input, map)) {
          found << " (" << worth->length_m << " m, its end sees " << worth->volume_m3 << " m^3)";
          if (config_.defer_small_frontiers && !deferring_ended_ && !a.waypoints.empty() &&
              worth->volume_m3 <= std::max(config_.local.termination_gain_m3,
                                           config_.defer_m3_per_m * worth->length_m)) {
            ++stats_.frontiers_deferred;
            deferred_goals_.push_back(a.waypoints.back());
            return Request(input, found.str() + ": deferred, it sees too little for the way");
          }
        }
        goal_ = a.waypoints.empty() ? std::nullopt : std::optional(a.waypoints.back());
        follower_.emplace(config_.follower, std::move(flown));
        state_ = ExplorerState::kGlobal;
        return Hold(input.T_O_B, found.str());
      }
      case PathAnswer::Status::kNoFrontierLeft:
        state_ = ExplorerState::kFinished;
        complete_ = true;
        return Hold(input.T_O_B, "explored: no frontier left");
      case PathAnswer::Status::kUnreachable:
      case PathAnswer::Status::kNoStart:
      case PathAnswer::Status::kRejected: {
        ++stats_.paths_unreachable;
        const bool no_start = a.status == PathAnswer::Status::kNoStart;
        if (a.status == PathAnswer::Status::kUnreachable && !deferred_goals_.empty()) {
          // No other frontier is reachable: the deferred ones are next, and every one after.
          deferred_goals_.clear();
          deferring_ended_ = true;
          ++stats_.deferrals_ended;
          return Request(input,
                         "no frontier but the deferred ones is reachable (" + a.reason + ")");
        }
        if (awaited_avoids_) {
          // The avoided waypoints may be what cut the way (tunnels, seed 9, moderate drift: the
          // only way on ran past them, and the mission ended "explored" at 90.8 % coverage).
          // Forget them; such an answer does not count towards the end.
          avoid_O_.clear();
          ++stats_.avoid_resets;
        } else if (no_start ? ++no_start_in_a_row_ >= 4 * config_.max_unreachable
                            : ++unreachable_in_a_row_ >= config_.max_unreachable) {
          state_ = ExplorerState::kFinished;
          return Hold(input.T_O_B, "explored: no reachable frontier left (" + a.reason + ")");
        }
        ++stats_.backtracks;
        follower_.emplace(config_.follower, BacktrackWaypoints());
        state_ = ExplorerState::kBacktracking;
        return Hold(input.T_O_B, "backtracking: " + a.reason);
      }
    }
  }
  if ((input.now - requested_at_).seconds() > config_.path_response_timeout_s) {
    return Request(input, "the last request went unanswered");
  }
  if ((input.now - requested_at_).seconds() > config_.await_budget_s) {
    if (!follower_) follower_.emplace(config_.follower, BacktrackWaypoints());
    const FollowDecision d = follower_->Update(input.T_O_B.position(), PosesOf(input), map);
    Count(d);
    if (d.state == FollowState::kFlying) {
      if (std::optional<ExplorerOutput> out =
              FlyPath(d, input, map, "awaiting a path, backing along the trajectory")) {
        return *out;
      }
    }
  }
  target_.reset();
  return Hold(input.T_O_B, "awaiting a path");
}

std::optional<Explorer::PathWorth> Explorer::Worth(const std::vector<PathWaypoint>& flown,
                                                   const ExplorerInput& input,
                                                   const MapQuery& map) const {
  PathWorth worth;
  Eigen::Vector3d from = input.T_O_B.position();
  for (const PathWaypoint& w : flown) {
    const std::optional<Eigen::Vector3d> p = Resolve(w, PosesOf(input));
    if (!p) return std::nullopt;
    worth.length_m += (*p - from).norm();
    from = *p;
  }
  worth.volume_m3 =
      gain_.Evaluate(map, from, input.T_O_B.yaw()).voxels * std::pow(map.grid().voxel_size(), 3);
  return worth;
}

void Explorer::GiveUp(const ExplorerInput& input) {
  ++stats_.goals_given_up;
  if (!goal_ || config_.max_goal_failures == 0) return;
  const std::map<uint32_t, Pose4Dof>& poses = PosesOf(input);
  const std::optional<Eigen::Vector3d> p = Resolve(*goal_, poses);
  if (!p) return;
  auto same = std::find_if(failed_goals_.begin(), failed_goals_.end(), [&](const FailedGoal& f) {
    const std::optional<Eigen::Vector3d> q = Resolve(f.goal, poses);
    return q && (*q - *p).norm() <= config_.exclude_radius_m;
  });
  if (same == failed_goals_.end()) {
    failed_goals_.push_back({*goal_, 0});
    same = std::prev(failed_goals_.end());
  }
  if (++same->failures == config_.max_goal_failures) ++stats_.frontiers_excluded;
}

void Explorer::Avoid(const Eigen::Vector3d& p_O) {
  if (config_.max_avoided == 0) return;
  if (avoid_O_.size() == static_cast<size_t>(config_.max_avoided)) avoid_O_.erase(avoid_O_.begin());
  avoid_O_.push_back(p_O);
  ++stats_.avoided;
}

void Explorer::Count(const FollowDecision& d) {
  stats_.waypoint_repairs += d.repaired;
  if (d.squeezed) ++stats_.squeezed_steps;
  if (d.detoured) ++stats_.detours;
  stats_.detour_expansions += d.detour_expansions;
}

ExplorerOutput Explorer::Follow(const ExplorerInput& input, const MapQuery& map) {
  FollowDecision d = follower_->Update(input.T_O_B.position(), PosesOf(input), map);
  Count(d);
  if (d.state == FollowState::kFlying) {
    if (std::optional<ExplorerOutput> out =
            FlyPath(d, input, map,
                    state_ == ExplorerState::kGlobal ? "global: flying the path"
                                                     : "backtracking along the trajectory")) {
      return *out;
    }
    ++stats_.blind_paths;
    const Eigen::Vector3d way = d.target_O - input.T_O_B.position();
    d.state = FollowState::kBlocked;  // waypoint_O: the target's waypoint
    std::ostringstream why;
    why << std::fixed << std::setprecision(2) << "the way to (" << d.target_O.x() << ", "
        << d.target_O.y() << ", " << d.target_O.z() << ") runs at " << std::setprecision(0)
        << std::atan2(way.z(), way.head<2>().norm()) / kDegToRad
        << " degrees, more steeply than the lidar sees, through space the window has not "
           "observed";
    d.reason = why.str();
  }
  switch (d.state) {
    case FollowState::kFlying:
      break;
    case FollowState::kArrived:
      follower_.reset();
      if (state_ == ExplorerState::kGlobal) avoid_O_.clear();
      ResetLocal(input.T_O_B);
      return Hold(input.T_O_B, "local: path flown");
    case FollowState::kBlocked:
      if (state_ == ExplorerState::kGlobal) Avoid(d.waypoint_O);
      [[fallthrough]];
    case FollowState::kLost:
      follower_.reset();
      if (state_ == ExplorerState::kGlobal && replans_ < config_.max_replans) {
        ++replans_;
        ++stats_.replans;
        return Request(input, d.reason);
      }
      if (state_ == ExplorerState::kGlobal) GiveUp(input);
      replans_ = 0;
      ResetLocal(input.T_O_B);
      return Hold(input.T_O_B, "local: " + d.reason);
  }
  Die("explorer: unknown follow state");
}

}  // namespace glocal::planning
