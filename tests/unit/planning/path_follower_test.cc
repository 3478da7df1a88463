#include "glocal/planning/path_follower.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include "fake_map.h"

namespace glocal::planning {
namespace {

using Eigen::Vector3d;

// An observed 20 x 20 x 4 m hall with a wall across x in [9, 11] for y < 6 (pass at y > 6).
test::FakeMap Hall() {
  test::FakeMap map;
  map.AddObserved({-10.0, -10.0, -2.0}, {10.0, 10.0, 2.0});
  map.AddObstacle({-1.0, -10.0, -2.0}, {1.0, 6.0, 2.0});
  return map;
}

TEST(PathFollower, ShortensToTheFarthestWaypointInSightAndArrives) {
  const test::FakeMap map = Hall();
  // Around the wall's end: (-5, 0) -> (-3, 8) -> (3, 8) -> (5, 0).
  PathFollower follower(PathFollowerConfig{}, {{std::nullopt, {-3.0, 8.0, 0.0}},
                                               {std::nullopt, {3.0, 8.0, 0.0}},
                                               {std::nullopt, {5.0, 0.0, 0.0}}});
  const std::map<uint32_t, Pose4Dof> poses;
  FollowDecision d = follower.Update({-5.0, 0.0, 0.0}, poses, map);
  ASSERT_EQ(d.state, FollowState::kFlying);
  EXPECT_EQ(d.target_O, Vector3d(-3.0, 8.0, 0.0));  // the wall hides the others
  EXPECT_EQ(d.beyond_O, (std::vector<Vector3d>{{3.0, 8.0, 0.0}, {5.0, 0.0, 0.0}}));
  EXPECT_EQ(follower.remaining(), 3u);
  // Past the wall's end everything is in sight: straight to the last one.
  d = follower.Update({2.0, 8.0, 0.0}, poses, map);
  ASSERT_EQ(d.state, FollowState::kFlying);
  EXPECT_EQ(d.target_O, Vector3d(5.0, 0.0, 0.0));
  EXPECT_TRUE(d.beyond_O.empty());
  EXPECT_EQ(follower.remaining(), 1u);
  EXPECT_EQ(follower.skipped(), 2u);
  d = follower.Update({5.1, 0.1, 0.0}, poses, map);
  EXPECT_EQ(d.state, FollowState::kArrived);
  EXPECT_EQ(follower.remaining(), 0u);
}

TEST(PathFollower, AnchoredWaypointsFollowTheirSubmap) {
  const test::FakeMap map = Hall();
  // A waypoint at (1, 0, 0) in submap 7, which sits at (-6, 8, 0) turned by 90 degrees.
  PathFollower follower(PathFollowerConfig{}, {{7u, {1.0, 0.0, 0.0}}});
  std::map<uint32_t, Pose4Dof> poses{
      {7u, Pose4Dof(Vector3d(-6.0, 8.0, 0.0), std::numbers::pi / 2)}};
  FollowDecision d = follower.Update({-5.0, 0.0, 0.0}, poses, map);
  ASSERT_EQ(d.state, FollowState::kFlying);
  EXPECT_NEAR((d.target_O - Vector3d(-6.0, 9.0, 0.0)).norm(), 0.0, 1e-12);
  // A correction moves the submap by 1 m: the waypoint moves with it.
  poses[7] = Pose4Dof(Vector3d(-5.0, 8.0, 0.0), std::numbers::pi / 2);
  d = follower.Update({-5.0, 0.0, 0.0}, poses, map);
  EXPECT_NEAR((d.target_O - Vector3d(-5.0, 9.0, 0.0)).norm(), 0.0, 1e-12);
  // Without the submap's pose the path is lost.
  d = follower.Update({-5.0, 0.0, 0.0}, {}, map);
  EXPECT_EQ(d.state, FollowState::kLost);
  EXPECT_EQ(d.reason, "waypoint submap 7 has no pose");
}

PathFollowerConfig NoDetours() {
  PathFollowerConfig config;
  config.detour_reach_m = 0.0;
  return config;
}

TEST(PathFollower, BlockedWhenTheWindowSeesAnObstacleAndFlyingIntoUnknownSpace) {
  test::FakeMap map = Hall();
  // Straight through the wall, without detours: blocked.
  PathFollower through(NoDetours(), {{std::nullopt, {5.0, 0.0, 0.0}}});
  const FollowDecision d = through.Update({-5.0, 0.0, 0.0}, {}, map);
  EXPECT_EQ(d.state, FollowState::kBlocked);
  EXPECT_FALSE(d.reason.empty());
  EXPECT_FALSE(d.detoured);
  // Out of the hall into space the window does not hold: flown (optimistic), not shortened.
  PathFollower out(PathFollowerConfig{},
                   {{std::nullopt, {-5.0, -15.0, 0.0}}, {std::nullopt, {-5.0, -25.0, 0.0}}});
  const FollowDecision o = out.Update({-5.0, -5.0, 0.0}, {}, map);
  ASSERT_EQ(o.state, FollowState::kFlying);
  EXPECT_EQ(o.target_O, Vector3d(-5.0, -15.0, 0.0));
  EXPECT_EQ(out.skipped(), 0u);
}

// A drifted submap put the path's waypoints into the wall; the window knows the way round its
// end (y > 6): the follower flies that instead, then what is left of the path.
TEST(PathFollower, DetoursThroughTheWindowWhereEveryWaypointIsBlocked) {
  const test::FakeMap map = Hall();
  const std::vector<PathWaypoint> path{{std::nullopt, {0.0, 0.0, 0.0}},  // in the wall
                                       {std::nullopt, {0.5, 3.0, 0.0}},  // in the wall
                                       {std::nullopt, {5.0, 0.0, 0.0}}};
  const Vector3d robot(-5.0, 0.0, 0.0);
  PathFollower follower(PathFollowerConfig{}, path);
  FollowDecision d = follower.Update(robot, {}, map);
  ASSERT_EQ(d.state, FollowState::kFlying) << d.reason;
  EXPECT_TRUE(d.detoured);
  EXPECT_GT(d.detour_expansions, 0u);
  EXPECT_EQ(follower.detours(), 1);
  EXPECT_TRUE(map.SegmentTraversable(robot, d.target_O, PathFollowerConfig{}.squeeze_radius_m));
  // Flown to its end, the detour leads round the wall to the last waypoint.
  Vector3d at = robot;
  for (int i = 0; i < 20 && d.state == FollowState::kFlying; ++i) {
    ASSERT_TRUE(map.SegmentTraversable(at, d.target_O, PathFollowerConfig{}.squeeze_radius_m))
        << at.transpose() << " -> " << d.target_O.transpose();
    at = d.target_O;
    d = follower.Update(at, {}, map);
  }
  EXPECT_EQ(d.state, FollowState::kArrived);
  EXPECT_LE((at - Vector3d(5.0, 0.0, 0.0)).norm(), PathFollowerConfig{}.arrival_radius_m);
  EXPECT_EQ(follower.detours(), 1);

  // A waypoint in the wall that the path ends with is passed once a detour is in its reach.
  PathFollower into(PathFollowerConfig{}, {{std::nullopt, {0.5, 3.0, 0.0}}});
  d = into.Update(robot, {}, map);
  at = robot;
  for (int i = 0; i < 20 && d.state == FollowState::kFlying; ++i) {
    at = d.target_O;
    d = into.Update(at, {}, map);
  }
  EXPECT_EQ(d.state, FollowState::kArrived) << d.reason;
  EXPECT_LE((at - Vector3d(0.5, 3.0, 0.0)).norm(), PathFollowerConfig{}.detour_reach_m);
  EXPECT_EQ(into.detours(), 2);

  // At most max_detours a path: none allowed, blocked.
  PathFollowerConfig none;
  none.max_detours = 0;
  PathFollower strict(none, path);
  EXPECT_EQ(strict.Update(robot, {}, map).state, FollowState::kBlocked);
}

TEST(PathFollower, PassesOverABlockedWaypointForTheNextOneInReach) {
  test::FakeMap map = Hall();
  // A pillar on the first waypoint; the second lies out of the hall, in space the window does
  // not hold (so shortening, which needs known free space, does not reach it), the third
  // behind the wall.
  map.AddObstacle({-3.5, -0.5, -2.0}, {-2.5, 0.5, 2.0});
  PathFollower follower(PathFollowerConfig{}, {{std::nullopt, {-3.0, 0.0, 0.0}},
                                               {std::nullopt, {-6.0, -14.0, 0.0}},
                                               {std::nullopt, {5.0, 0.0, 0.0}}});
  const FollowDecision d = follower.Update({-6.0, 0.0, 0.0}, {}, map);
  ASSERT_EQ(d.state, FollowState::kFlying) << d.reason;
  EXPECT_EQ(d.target_O, Vector3d(-6.0, -14.0, 0.0));
  EXPECT_EQ(follower.skipped(), 1u);
  EXPECT_EQ(follower.remaining(), 2u);
}

// A 2.4 m wide corridor along x (walls for |y| >= 1.2 m): its centre line clears 1.2 m.
test::FakeMap Corridor() {
  test::FakeMap map;
  map.AddObserved({-10.0, -10.0, -2.0}, {10.0, 10.0, 2.0});
  map.AddObstacle({-10.0, -10.0, -2.0}, {10.0, -1.2, 2.0});
  map.AddObstacle({-10.0, 1.2, -2.0}, {10.0, 10.0, 2.0});
  return map;
}

TEST(PathFollower, RepairsWaypointsADriftedSubmapPutBesideAWall) {
  const test::FakeMap map = Corridor();
  // The path runs 0.5 m from the wall (0.7 m off the centre line), too close for the 0.8 m
  // radius: a drifted submap's skeleton.
  const std::vector<PathWaypoint> path{{std::nullopt, {-2.0, 0.7, 0.0}},
                                       {std::nullopt, {4.0, 0.7, 0.0}}};
  PathFollowerConfig unrepaired = NoDetours();
  unrepaired.repair_distance_m = 0.0;
  PathFollower blocked(unrepaired, path);
  const FollowDecision b = blocked.Update({-6.0, 0.0, 0.0}, {}, map);
  EXPECT_EQ(b.state, FollowState::kBlocked);
  EXPECT_NE(b.reason.find("the robot at (-6.00, 0.00, 0.00), window distance 1.20 m"),
            std::string::npos)
      << b.reason;

  // Repaired, each moves to where the window's clearance is largest within 0.6 m: the centre
  // line, 3 voxels of 0.2 m across (y = 0.1 m, clearing 1.1 m).
  PathFollower follower(PathFollowerConfig{}, path);
  FollowDecision d = follower.Update({-6.0, 0.0, 0.0}, {}, map);
  ASSERT_EQ(d.state, FollowState::kFlying) << d.reason;
  EXPECT_EQ(d.repaired, 2u);
  EXPECT_NEAR((d.target_O - Vector3d(4.0, 0.1, 0.0)).norm(), 0.0, 1e-9);
  // Reached where it was moved to, the path is flown.
  d = follower.Update({3.9, 0.1, 0.0}, {}, map);
  EXPECT_EQ(d.state, FollowState::kArrived);
}

TEST(PathFollower, SqueezesThroughANarrowPlaceOnlyWhereNothingIsInReachAtTheRadius) {
  test::FakeMap map = Corridor();
  // For x in [0, 4] the corridor narrows to 1.4 m: 0.7 m of clearance, below the 0.8 m radius
  // and above the 0.6 m squeeze radius.
  map.AddObstacle({0.0, -1.2, -2.0}, {4.0, -0.7, 2.0});
  map.AddObstacle({0.0, 0.7, -2.0}, {4.0, 1.2, 2.0});
  const std::vector<PathWaypoint> path{{std::nullopt, {-1.0, 0.0, 0.0}},
                                       {std::nullopt, {6.0, 0.0, 0.0}}};
  PathFollower follower(PathFollowerConfig{}, path);
  // Before the narrow place, the first waypoint is in reach at the radius.
  FollowDecision d = follower.Update({-6.0, 0.0, 0.0}, {}, map);
  ASSERT_EQ(d.state, FollowState::kFlying) << d.reason;
  EXPECT_EQ(d.target_O, Vector3d(-1.0, 0.0, 0.0));
  EXPECT_FALSE(d.squeezed);
  // There, only the squeeze radius reaches the second.
  d = follower.Update({-1.0, 0.0, 0.0}, {}, map);
  ASSERT_EQ(d.state, FollowState::kFlying) << d.reason;
  EXPECT_EQ(d.target_O, Vector3d(6.0, 0.0, 0.0));
  EXPECT_TRUE(d.squeezed);
  // Without a smaller radius the path is blocked.
  PathFollowerConfig no_squeeze = NoDetours();
  no_squeeze.squeeze_radius_m = no_squeeze.robot_radius_m;
  PathFollower strict(no_squeeze, path);
  EXPECT_EQ(strict.Update({-1.0, 0.0, 0.0}, {}, map).state, FollowState::kBlocked);
}

TEST(PathFollower, ConfigValidationNamesTheField) {
  PathFollowerConfig config;
  config.arrival_radius_m = 0.0;
  const ConfigErrors errors = ValidateConfig(config, "path_follower");
  ASSERT_EQ(errors.errors().size(), 1u);
  EXPECT_EQ(errors.errors()[0].path, "path_follower.arrival_radius_m");
  PathFollowerConfig wide;
  wide.squeeze_radius_m = wide.robot_radius_m + 0.1;
  const ConfigErrors wide_errors = ValidateConfig(wide, "path_follower");
  ASSERT_EQ(wide_errors.errors().size(), 1u);
  EXPECT_EQ(wide_errors.errors()[0].path, "path_follower.squeeze_radius_m");
  // Detours clear the squeeze radius: it must not be 0 with them.
  PathFollowerConfig zero;
  zero.squeeze_radius_m = 0.0;
  const ConfigErrors zero_errors = ValidateConfig(zero, "path_follower");
  ASSERT_EQ(zero_errors.errors().size(), 1u);
  EXPECT_EQ(zero_errors.errors()[0].path, "path_follower.squeeze_radius_m");
  zero.detour_reach_m = 0.0;
  EXPECT_TRUE(ValidateConfig(zero, "path_follower").ok());
}

}  // namespace
}  // namespace glocal::planning
