#pragma once

// The planner stand-in `planner: route`: flies a fixed route in the odometry frame, the way a
// real planner would (it only ever sees the odometry pose). The route is either configured or
// the collision-free route a world generator emits (published by the simulator at start-up).
// Pure pursuit: the target is the point `lookahead_m` further along the route than the
// vehicle's projection on it, so the vehicle keeps its speed and stays near the route.

#include <cstddef>
#include <string>
#include <vector>

#include "glocal/common/config.h"
#include "glocal/common/result.h"
#include "glocal/common/transform.h"

namespace glocal::planning {

struct WaypointConfig {
  std::vector<double> position;  // [x, y, z], odometry frame

  template <class V>
  void VisitFields(V& v) {
    v("position", position, "[x, y, z] in m, odometry frame");
  }
  void Validate(ConfigErrors& e) const {
    e.Check(position.size() == 3, "position", position, "must be [x, y, z]");
  }
};

struct RouteConfig {
  std::vector<WaypointConfig> waypoints;  // empty: the route the simulator publishes
  double speed_mps = 1.0;
  double lookahead_m = 1.0;
  double arrival_radius_m = 0.3;      // the route is done when the vehicle is this close to its end
  bool face_travel_direction = true;  // yaw along the route (the lidar looks ahead)

  template <class V>
  void VisitFields(V& v) {
    v("waypoints", waypoints, "route in the odometry frame (empty: the world generator's route)");
    v("speed_mps", speed_mps, "commanded speed");
    v("lookahead_m", lookahead_m, "pure-pursuit lookahead along the route");
    v("arrival_radius_m", arrival_radius_m, "distance to the last waypoint that ends the route");
    v("face_travel_direction", face_travel_direction,
      "yaw along the route (else keep the start yaw)");
  }
  void Validate(ConfigErrors& e) const {
    e.Check(waypoints.empty() || waypoints.size() >= 2, "waypoints", waypoints,
            "needs at least 2 waypoints (or none: the generator's route)");
    e.Check(speed_mps > 0.0, "speed_mps", speed_mps, "must be > 0");
    e.Check(lookahead_m > 0.0 && lookahead_m <= 5.0, "lookahead_m", lookahead_m,
            "must be in (0, 5]");
    e.Check(arrival_radius_m > 0.0, "arrival_radius_m", arrival_radius_m, "must be > 0");
  }
  std::vector<Vector3> Points() const;
};

struct RouteCommand {
  Pose4Dof target_O;
  double max_speed_mps = 0.0;
  bool hold = false;  // route done: hover at the end
};

class RoutePlanner {
 public:
  // Fails on fewer than 2 points or a route of zero length.
  static Result<RoutePlanner> Create(const RouteConfig& config, std::vector<Vector3> route_O,
                                     double start_yaw);

  RouteCommand Update(const Pose4Dof& odometry_T_O_B);
  bool done() const { return done_; }
  double progress_m() const { return progress_m_; }
  double length_m() const { return cumulative_.back(); }

 private:
  RoutePlanner(const RouteConfig& config, std::vector<Vector3> route, double start_yaw);
  Vector3 PointAt(double s) const;
  Vector3 TangentAt(double s) const;
  size_t SegmentAt(double s) const;

  RouteConfig config_;
  std::vector<Vector3> route_;
  std::vector<double> cumulative_;  // route length up to each point
  double progress_m_ = 0.0;         // monotonic: the projection never goes back
  double yaw_;
  bool done_ = false;
};

}  // namespace glocal::planning
