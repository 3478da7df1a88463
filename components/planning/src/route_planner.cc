#include "glocal/planning/route_planner.h"

#include <algorithm>
#include <cmath>

namespace glocal::planning {

std::vector<Vector3> RouteConfig::Points() const {
  std::vector<Vector3> out;
  out.reserve(waypoints.size());
  for (const auto& w : waypoints) out.emplace_back(w.position[0], w.position[1], w.position[2]);
  return out;
}

Result<RoutePlanner> RoutePlanner::Create(const RouteConfig& config, std::vector<Vector3> route_O,
                                          double start_yaw) {
  if (route_O.size() < 2) {
    return Error{"route has " + std::to_string(route_O.size()) + " waypoints; needs at least 2"};
  }
  // Consecutive duplicates would give zero-length segments without a direction.
  std::vector<Vector3> route;
  for (const auto& p : route_O) {
    if (route.empty() || (p - route.back()).norm() > 1e-9) route.push_back(p);
  }
  if (route.size() < 2) return Error{"route has zero length"};
  return RoutePlanner(config, std::move(route), start_yaw);
}

RoutePlanner::RoutePlanner(const RouteConfig& config, std::vector<Vector3> route, double start_yaw)
    : config_(config), route_(std::move(route)), yaw_(start_yaw) {
  cumulative_.resize(route_.size(), 0.0);
  for (size_t i = 1; i < route_.size(); ++i) {
    cumulative_[i] = cumulative_[i - 1] + (route_[i] - route_[i - 1]).norm();
  }
}

size_t RoutePlanner::SegmentAt(double s) const {
  const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), s);
  const size_t upper = static_cast<size_t>(it - cumulative_.begin());
  return std::clamp<size_t>(upper, 1, route_.size() - 1) - 1;
}

Vector3 RoutePlanner::PointAt(double s) const {
  s = std::clamp(s, 0.0, length_m());
  const size_t i = SegmentAt(s);
  const double length = cumulative_[i + 1] - cumulative_[i];
  return route_[i] + (route_[i + 1] - route_[i]) * ((s - cumulative_[i]) / length);
}

Vector3 RoutePlanner::TangentAt(double s) const {
  const size_t i = SegmentAt(std::clamp(s, 0.0, length_m()));
  return (route_[i + 1] - route_[i]).normalized();
}

RouteCommand RoutePlanner::Update(const Pose4Dof& odometry_T_O_B) {
  const Vector3& p = odometry_T_O_B.position();
  // Project onto the route ahead of the current progress only (a route may cross itself), at
  // most two lookaheads further, so the projection cannot jump to a later pass nearby.
  const double window_end = std::min(length_m(), progress_m_ + 2.0 * config_.lookahead_m);
  double best_s = progress_m_;
  double best_d = (PointAt(progress_m_) - p).squaredNorm();
  for (size_t i = SegmentAt(progress_m_); i + 1 < route_.size() && cumulative_[i] <= window_end;
       ++i) {
    const Vector3 a = route_[i];
    const Vector3 ab = route_[i + 1] - a;
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    const double s = std::clamp(cumulative_[i] + t * ab.norm(), progress_m_, window_end);
    const double d = (PointAt(s) - p).squaredNorm();
    if (d < best_d) {
      best_d = d;
      best_s = s;
    }
  }
  progress_m_ = best_s;
  const double target_s = std::min(length_m(), progress_m_ + config_.lookahead_m);
  if (config_.face_travel_direction) {
    const Vector3 t = TangentAt(target_s);
    if (t.head<2>().norm() > 1e-6) yaw_ = std::atan2(t.y(), t.x());
  }
  RouteCommand command;
  command.target_O = Pose4Dof(PointAt(target_s), yaw_);
  command.max_speed_mps = config_.speed_mps;
  if (length_m() - progress_m_ <= config_.lookahead_m &&
      (route_.back() - p).norm() <= config_.arrival_radius_m) {
    done_ = true;
  }
  command.hold = done_;
  return command;
}

}  // namespace glocal::planning
