#include "glocal/planning/route_planner.h"

#include <gtest/gtest.h>

#include <cmath>

namespace glocal::planning {
namespace {

// Distance from p to the polyline.
double DistanceToRoute(const std::vector<Vector3>& route, const Vector3& p) {
  double best = 1e9;
  for (size_t i = 0; i + 1 < route.size(); ++i) {
    const Vector3 ab = route[i + 1] - route[i];
    const double t = std::clamp((p - route[i]).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (route[i] + t * ab - p).norm());
  }
  return best;
}

// A point mass that moves towards the target at the commanded speed.
struct PointMass {
  Pose4Dof pose;
  void Track(const RouteCommand& c, double dt) {
    const Vector3 d = c.target_O.position() - pose.position();
    const double step = std::min(d.norm(), c.max_speed_mps * dt);
    pose =
        Pose4Dof(d.norm() > 0 ? Vector3(pose.position() + d.normalized() * step) : pose.position(),
                 c.target_O.yaw());
  }
};

TEST(RoutePlannerTest, RejectsDegenerateRoutes) {
  RouteConfig config;
  EXPECT_FALSE(RoutePlanner::Create(config, {Vector3::Zero()}, 0.0).ok());
  const auto same = RoutePlanner::Create(config, {Vector3::Zero(), Vector3::Zero()}, 0.0);
  ASSERT_FALSE(same.ok());
  EXPECT_NE(same.reason().find("zero length"), std::string::npos);
}

TEST(RoutePlannerTest, FliesAnLShapedRouteToItsEndStayingClose) {
  const std::vector<Vector3> route = {{0, 0, 0}, {10, 0, 0}, {10, 6, 1}};
  RouteConfig config;
  config.lookahead_m = 1.0;
  auto planner = RoutePlanner::Create(config, route, 0.0);
  ASSERT_TRUE(planner.ok()) << planner.reason();
  EXPECT_DOUBLE_EQ(planner->length_m(), 10.0 + std::sqrt(37.0));
  PointMass vehicle{Pose4Dof(Vector3::Zero(), 0.0)};
  double last_progress = 0.0;
  double worst = 0.0;
  int steps = 0;
  for (; steps < 10000 && !planner->done(); ++steps) {
    const RouteCommand c = planner->Update(vehicle.pose);
    EXPECT_GE(planner->progress_m(), last_progress);
    last_progress = planner->progress_m();
    EXPECT_DOUBLE_EQ(c.max_speed_mps, 1.0);
    vehicle.Track(c, 0.01);
    worst = std::max(worst, DistanceToRoute(route, vehicle.pose.position()));
  }
  ASSERT_TRUE(planner->done());
  EXPECT_LT((vehicle.pose.position() - route.back()).norm(), config.arrival_radius_m + 1e-9);
  // Cutting the corner by at most half the lookahead.
  EXPECT_LT(worst, 0.5 * config.lookahead_m);
  // Travelled about the route length at 1 m/s (plus the corner cut).
  EXPECT_NEAR(steps * 0.01, planner->length_m(), 1.0);
  EXPECT_TRUE(planner->Update(vehicle.pose).hold);
}

TEST(RoutePlannerTest, FacesTheTravelDirection) {
  RouteConfig config;
  auto planner = RoutePlanner::Create(config, {{0, 0, 0}, {0, 5, 0}}, 0.3);
  ASSERT_TRUE(planner.ok());
  EXPECT_NEAR(planner->Update(Pose4Dof(Vector3::Zero(), 0.3)).target_O.yaw(), M_PI / 2, 1e-12);
  config.face_travel_direction = false;
  auto fixed = RoutePlanner::Create(config, {{0, 0, 0}, {0, 5, 0}}, 0.3);
  ASSERT_TRUE(fixed.ok());
  EXPECT_NEAR(fixed->Update(Pose4Dof(Vector3::Zero(), 0.3)).target_O.yaw(), 0.3, 1e-12);
}

TEST(RoutePlannerTest, DoesNotJumpToALaterPassOfACrossingRoute) {
  // An out-and-back route: its return leg passes the start again.
  const std::vector<Vector3> route = {{0, 0, 0}, {5, 0, 0}, {5, 0.5, 0}, {0, 0.5, 0}};
  RouteConfig config;
  auto planner = RoutePlanner::Create(config, route, 0.0);
  ASSERT_TRUE(planner.ok());
  // Standing at the start, which is 0.5 m from the return leg: progress must stay near 0.
  planner->Update(Pose4Dof(Vector3(0, 0.25, 0), 0.0));
  EXPECT_LT(planner->progress_m(), 1.0);
}

}  // namespace
}  // namespace glocal::planning
