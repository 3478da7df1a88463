#include "glocal/planning/path_follower.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>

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
  EXPECT_EQ(follower.remaining(), 3u);
  // Past the wall's end everything is in sight: straight to the last one.
  d = follower.Update({2.0, 8.0, 0.0}, poses, map);
  ASSERT_EQ(d.state, FollowState::kFlying);
  EXPECT_EQ(d.target_O, Vector3d(5.0, 0.0, 0.0));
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

TEST(PathFollower, BlockedWhenTheWindowSeesAnObstacleAndFlyingIntoUnknownSpace) {
  test::FakeMap map = Hall();
  // Straight through the wall: blocked.
  PathFollower through(PathFollowerConfig{}, {{std::nullopt, {5.0, 0.0, 0.0}}});
  const FollowDecision d = through.Update({-5.0, 0.0, 0.0}, {}, map);
  EXPECT_EQ(d.state, FollowState::kBlocked);
  EXPECT_FALSE(d.reason.empty());
  // Out of the hall into space the window does not hold: flown (optimistic), not shortened.
  PathFollower out(PathFollowerConfig{},
                   {{std::nullopt, {-5.0, -15.0, 0.0}}, {std::nullopt, {-5.0, -25.0, 0.0}}});
  const FollowDecision o = out.Update({-5.0, -5.0, 0.0}, {}, map);
  ASSERT_EQ(o.state, FollowState::kFlying);
  EXPECT_EQ(o.target_O, Vector3d(-5.0, -15.0, 0.0));
  EXPECT_EQ(out.skipped(), 0u);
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

TEST(PathFollower, ConfigValidationNamesTheField) {
  PathFollowerConfig config;
  config.arrival_radius_m = 0.0;
  const ConfigErrors errors = ValidateConfig(config, "path_follower");
  ASSERT_EQ(errors.errors().size(), 1u);
  EXPECT_EQ(errors.errors()[0].path, "path_follower.arrival_radius_m");
}

}  // namespace
}  // namespace glocal::planning
