#include "glocal/planning/explorer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <numbers>
#include <vector>

#include "fake_map.h"
#include "glocal/common/transform.h"

namespace glocal::planning {
namespace {

using Eigen::Vector3d;

// A fully observed, empty 80 x 80 x 4 m hall (beyond the lidar range all round): nothing to
// see, so local planning is exhausted as soon as it may be.
test::FakeMap ObservedHall() {
  test::FakeMap map;
  map.AddObserved({-40.0, -40.0, -20.0}, {40.0, 40.0, 20.0});
  map.AddObstacle({-40.0, -40.0, -20.0}, {40.0, 40.0, -2.0});  // floor
  map.AddObstacle({-40.0, -40.0, 2.0}, {40.0, 40.0, 20.0});    // ceiling
  return map;
}

// Blocked paths replan only where the window shows no detour (PathFollower): the tests of
// replanning switch detours off.
ExplorerConfig NoDetours() {
  ExplorerConfig config;
  config.follower.detour_reach_m = 0.0;
  return config;
}

struct Flight {
  explicit Flight(const ExplorerConfig& config = {}) : explorer(config, 1) {}

  Explorer explorer;
  SimTime now = SimTime::Zero();
  Pose4Dof pose;
  std::map<uint32_t, Pose4Dof> poses;

  // One 0.1 s step; the robot jumps to the commanded target (a perfect vehicle).
  ExplorerOutput Step(const test::FakeMap& map, std::vector<PathAnswer> answers = {}) {
    ExplorerInput in;
    in.now = now;
    in.T_O_B = pose;
    in.submap_poses = &poses;
    in.answers = std::move(answers);
    ExplorerOutput out = explorer.Step(in, map);
    if (!out.hold) pose = out.target_O;
    now += SimTime::FromSeconds(0.1);
    return out;
  }
  // Steps until the explorer asks for a path; its id (0 if it did not within `steps`).
  uint64_t UntilRequest(const test::FakeMap& map, int steps = 100) {
    for (int i = 0; i < steps; ++i) {
      const ExplorerOutput out = Step(map);
      if (out.request_id) return *out.request_id;
    }
    return 0;
  }
};

PathAnswer Answer(uint64_t id, PathAnswer::Status status,
                  std::vector<PathWaypoint> waypoints = {}) {
  PathAnswer a;
  a.request_id = id;
  a.status = status;
  a.reason = status == PathAnswer::Status::kFound ? "" : "because";
  a.waypoints = std::move(waypoints);
  return a;
}

TEST(Explorer, NothingToSeeAsksForAFrontierAndFinishesWhenNoneIsLeft) {
  const test::FakeMap map = ObservedHall();
  Flight run;
  const uint64_t id = run.UntilRequest(map);
  ASSERT_NE(id, 0u) << "local planning in a fully observed hall must end";
  EXPECT_EQ(run.explorer.state(), ExplorerState::kAwaitingPath);
  // Holding while it waits; a stale answer changes nothing.
  ExplorerOutput out = run.Step(map, {Answer(id + 7, PathAnswer::Status::kNoFrontierLeft)});
  EXPECT_TRUE(out.hold);
  EXPECT_EQ(run.explorer.state(), ExplorerState::kAwaitingPath);
  out = run.Step(map, {Answer(id, PathAnswer::Status::kNoFrontierLeft)});
  EXPECT_EQ(run.explorer.state(), ExplorerState::kFinished);
  EXPECT_TRUE(run.explorer.complete());
  EXPECT_TRUE(out.hold);
  out = run.Step(map);
  EXPECT_EQ(out.state, ExplorerState::kFinished);
  EXPECT_EQ(out.reason, "explored: no frontier left");
}

TEST(Explorer, FliesAnAnchoredPathThenPlansLocallyAgain) {
  const test::FakeMap map = ObservedHall();
  Flight run;
  run.poses[4] = Pose4Dof(Vector3d(2.0, 0.0, 0.0), 0.0);
  const uint64_t id = run.UntilRequest(map);
  ASSERT_NE(id, 0u);
  // Two vertices anchored to submap 4, (5, 0, 0) and (5, 5, 0) in O, then the frontier point
  // (5, 8, 0), which is not flown to.
  run.Step(map, {Answer(id, PathAnswer::Status::kFound,
                        {{4u, Vector3d(3.0, 0.0, 0.0)},
                         {4u, Vector3d(3.0, 5.0, 0.0)},
                         {4u, Vector3d(3.0, 8.0, 0.0)}})});
  EXPECT_EQ(run.explorer.state(), ExplorerState::kGlobal);
  // The hall is free: shortening goes straight for the last vertex.
  const ExplorerOutput out = run.Step(map);
  ASSERT_FALSE(out.hold);
  EXPECT_EQ(out.target_O.position(), Vector3d(5.0, 5.0, 0.0));
  run.Step(map);  // arrives (the test's vehicle is perfect)
  EXPECT_EQ(run.explorer.state(), ExplorerState::kLocal);
  EXPECT_EQ(run.explorer.stats().paths_found, 1u);
}

TEST(Explorer, BacktracksWhenNoFrontierIsReachableAndEndsAfterMaxUnreachable) {
  const test::FakeMap map = ObservedHall();
  Flight run;
  const int max_unreachable = ExplorerConfig{}.max_unreachable;
  for (int i = 0; i < max_unreachable; ++i) {
    const uint64_t id = run.UntilRequest(map, 400);
    ASSERT_NE(id, 0u) << "answer " << i;
    run.Step(map, {Answer(id, PathAnswer::Status::kUnreachable)});
    if (i + 1 < max_unreachable) {
      EXPECT_EQ(run.explorer.state(), ExplorerState::kBacktracking) << "answer " << i;
    }
  }
  EXPECT_EQ(run.explorer.state(), ExplorerState::kFinished);
  EXPECT_FALSE(run.explorer.complete());
  EXPECT_EQ(run.explorer.stats().backtracks, static_cast<uint64_t>(max_unreachable - 1));
}

// Backtracking goes back along the trajectory until it is backtrack_distance_m away, however
// often the robot went back and forth before.
TEST(Explorer, BacktracksToWhereItIsTheDistanceAway) {
  const test::FakeMap map = ObservedHall();
  Flight run;
  uint64_t id = run.UntilRequest(map);
  ASSERT_NE(id, 0u);
  // 10 m along +x, then 4 times back and forth over the last 3 m.
  std::vector<PathWaypoint> shuttle = {{std::nullopt, Vector3d(10.0, 0.0, 0.0)}};
  for (int i = 0; i < 4; ++i) {
    shuttle.push_back({std::nullopt, Vector3d(7.0, 0.0, 0.0)});
    shuttle.push_back({std::nullopt, Vector3d(10.0, 0.0, 0.0)});
  }
  shuttle.push_back({std::nullopt, Vector3d(10.0, 1.0, 0.0)});  // the frontier point
  run.Step(map, {Answer(id, PathAnswer::Status::kFound, shuttle)});
  for (int i = 0; i < 400 && run.explorer.state() == ExplorerState::kGlobal; ++i) run.Step(map);
  ASSERT_EQ(run.explorer.state(), ExplorerState::kLocal);
  ASSERT_NEAR(run.pose.position().x(), 10.0, 0.5);
  id = run.UntilRequest(map);
  ASSERT_NE(id, 0u);
  const Vector3d from = run.pose.position();
  run.Step(map, {Answer(id, PathAnswer::Status::kUnreachable)});
  ASSERT_EQ(run.explorer.state(), ExplorerState::kBacktracking);
  for (int i = 0; i < 400 && run.explorer.state() == ExplorerState::kBacktracking; ++i) {
    run.Step(map);
  }
  EXPECT_GE((run.pose.position() - from).norm(), ExplorerConfig{}.backtrack_distance_m - 0.5);
}

// A request that avoided blocked waypoints and found nothing drops them and does not count
// towards the end: they may be what cut the way.
TEST(Explorer, NoPathWithAvoidedWaypointsDropsThemAndDoesNotEndTheMission) {
  test::FakeMap map = ObservedHall();
  map.AddObstacle({4.0, -10.0, -2.0}, {4.5, 10.0, 2.0});
  Flight run(NoDetours());
  uint64_t id = run.UntilRequest(map);
  ASSERT_NE(id, 0u);
  run.Step(
      map,
      {Answer(id, PathAnswer::Status::kFound,
              {{std::nullopt, Vector3d(4.2, 0.0, 0.0)}, {std::nullopt, Vector3d(4.2, 1.0, 0.0)}})});
  ExplorerOutput out = run.Step(map);  // blocked: replans, avoiding the waypoint
  ASSERT_TRUE(out.request_id.has_value());
  ASSERT_EQ(out.avoid_O.size(), 1u);
  const int max_unreachable = ExplorerConfig{}.max_unreachable;
  for (int i = 0; i < max_unreachable; ++i) {
    run.Step(map, {Answer(*out.request_id, PathAnswer::Status::kUnreachable)});
    ASSERT_EQ(run.explorer.state(), ExplorerState::kBacktracking) << "answer " << i;
    out = {};
    for (int k = 0; k < 400 && !out.request_id; ++k) out = run.Step(map);
    ASSERT_TRUE(out.request_id.has_value()) << "answer " << i;
    EXPECT_TRUE(out.avoid_O.empty());
  }
  EXPECT_EQ(run.explorer.stats().avoid_resets, 1u);
  // Only the answers to avoid-free requests count: the first of them was answer 1.
  run.Step(map, {Answer(*out.request_id, PathAnswer::Status::kUnreachable)});
  EXPECT_EQ(run.explorer.state(), ExplorerState::kFinished);
}

// The maze seed-1 loop: every path to the frontier runs into a wall the window sees (the
// frontier lies beyond a submap placed metres off). After max_goal_failures given-up paths to
// it, requests exclude it.
TEST(Explorer, AFrontierWhosePathsAreGivenUpIsExcludedFromLaterRequests) {
  test::FakeMap map = ObservedHall();
  map.AddObstacle({4.0, -10.0, -2.0}, {4.5, 10.0, 2.0});
  Flight run(NoDetours());
  run.poses[5] = Pose4Dof(Vector3d(1.0, 0.0, 0.0), 0.0);
  const ExplorerConfig config;
  // Anchored to submap 5: the blocked vertex at (4.2, 0, 0) and the goal at (4.2, 1, 0) in O.
  const std::vector<PathWaypoint> blocked = {{5, Vector3d(3.2, 0.0, 0.0)},
                                             {5, Vector3d(3.2, 1.0, 0.0)}};
  ExplorerOutput out;
  for (int k = 0; k < 400 && !out.request_id; ++k) out = run.Step(map);
  for (int given_up = 0; given_up < config.max_goal_failures; ++given_up) {
    ASSERT_TRUE(out.request_id.has_value()) << "give-up " << given_up;
    EXPECT_TRUE(out.exclude_O.empty()) << "give-up " << given_up;
    // The first answer and every replan lead to the same blocked path.
    for (int replan = 0; replan <= config.max_replans; ++replan) {
      run.Step(map, {Answer(*out.request_id, PathAnswer::Status::kFound, blocked)});
      ASSERT_EQ(run.explorer.state(), ExplorerState::kGlobal);
      out = run.Step(map);
      if (replan < config.max_replans) {
        ASSERT_TRUE(out.request_id.has_value()) << replan;
      }
    }
    EXPECT_EQ(run.explorer.state(), ExplorerState::kLocal) << out.reason;
    EXPECT_EQ(run.explorer.stats().goals_given_up, static_cast<uint64_t>(given_up + 1));
    out = {};
    for (int k = 0; k < 400 && !out.request_id; ++k) out = run.Step(map);
  }
  ASSERT_TRUE(out.request_id.has_value());
  EXPECT_EQ(run.explorer.stats().frontiers_excluded, 1u);
  ASSERT_EQ(out.exclude_O.size(), 1u);
  EXPECT_NEAR((out.exclude_O[0] - Vector3d(4.2, 1.0, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_EQ(out.exclude_radius_m, config.exclude_radius_m);
  // The excluded goal follows its submap.
  run.poses[5] = Pose4Dof(Vector3d(1.5, 0.0, 0.0), 0.0);
  run.Step(map, {Answer(*out.request_id, PathAnswer::Status::kUnreachable)});
  out = {};
  for (int k = 0; k < 400 && !out.request_id; ++k) out = run.Step(map);
  ASSERT_TRUE(out.request_id.has_value());
  ASSERT_EQ(out.exclude_O.size(), 1u);
  EXPECT_NEAR((out.exclude_O[0] - Vector3d(4.7, 1.0, 0.0)).norm(), 0.0, 1e-12);

  // Without exclusions (0), the same give-ups never exclude it.
  ExplorerConfig never;
  never.max_goal_failures = 0;
  ASSERT_TRUE(ValidateConfig(never).ok());
  never.exclude_radius_m = -1.0;
  EXPECT_FALSE(ValidateConfig(never).ok());
}

// A path whose end sees little unknown volume for the way there is not flown: its frontier is
// excluded and the next closest is asked for; one whose end sees unknown space is flown. When no
// other frontier is reachable the deferred ones are asked for again and flown.
TEST(Explorer, DefersAFrontierWhosePathEndSeesNothingUntilNoOtherIsReachable) {
  // The hall, unobserved beyond x = 25 m: out of the lidar's reach from where local planning
  // samples around the origin, in reach from x = 20 m.
  test::FakeMap map;
  map.AddObserved({-40.0, -40.0, -20.0}, {25.0, 40.0, 20.0});
  map.AddObstacle({-40.0, -40.0, -20.0}, {40.0, 40.0, -2.0});
  map.AddObstacle({-40.0, -40.0, 2.0}, {40.0, 40.0, 20.0});
  ExplorerConfig config;
  config.defer_small_frontiers = true;
  Flight run(config);
  ExplorerOutput out;
  for (int k = 0; k < 100 && !out.request_id; ++k) out = run.Step(map);
  ASSERT_TRUE(out.request_id.has_value());
  EXPECT_TRUE(out.exclude_O.empty());
  // Flown, the path would end at (3, 0, 0), inside the observed hall: deferred.
  const std::vector<PathWaypoint> small = {{std::nullopt, Vector3d(2.0, 0.0, 0.0)},
                                           {std::nullopt, Vector3d(3.0, 0.0, 0.0)},
                                           {std::nullopt, Vector3d(3.0, 1.0, 0.0)}};
  out = run.Step(map, {Answer(*out.request_id, PathAnswer::Status::kFound, small)});
  EXPECT_EQ(run.explorer.state(), ExplorerState::kAwaitingPath);
  EXPECT_TRUE(out.hold);
  ASSERT_TRUE(out.request_id.has_value()) << out.reason;
  ASSERT_EQ(out.exclude_O.size(), 1u);
  EXPECT_NEAR((out.exclude_O[0] - Vector3d(3.0, 1.0, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_EQ(out.exclude_radius_m, config.exclude_radius_m);
  EXPECT_EQ(run.explorer.stats().frontiers_deferred, 1u);
  // The next one's path ends at (20, 0, 0), in sight of the unobserved space: flown.
  const std::vector<PathWaypoint> large = {{std::nullopt, Vector3d(20.0, 0.0, 0.0)},
                                           {std::nullopt, Vector3d(25.5, 0.0, 0.0)}};
  const uint64_t second = *out.request_id;
  run.Step(map, {Answer(second, PathAnswer::Status::kFound, large)});
  EXPECT_EQ(run.explorer.state(), ExplorerState::kGlobal);
  EXPECT_EQ(run.explorer.stats().frontiers_deferred, 1u);

  // Seen against the way there: the same path is deferred where each metre must buy more.
  ExplorerConfig demanding = config;
  demanding.defer_m3_per_m = 1e6;
  Flight far(demanding);
  out = {};
  for (int k = 0; k < 100 && !out.request_id; ++k) out = far.Step(map);
  ASSERT_TRUE(out.request_id.has_value());
  out = far.Step(map, {Answer(*out.request_id, PathAnswer::Status::kFound, large)});
  EXPECT_EQ(far.explorer.state(), ExplorerState::kAwaitingPath);
  EXPECT_TRUE(out.request_id.has_value());
  EXPECT_EQ(far.explorer.stats().frontiers_deferred, 1u);

  // Again from the start: no frontier but the deferred one is reachable.
  Flight again(config);
  out = {};
  for (int k = 0; k < 100 && !out.request_id; ++k) out = again.Step(map);
  ASSERT_TRUE(out.request_id.has_value());
  out = again.Step(map, {Answer(*out.request_id, PathAnswer::Status::kFound, small)});
  ASSERT_TRUE(out.request_id.has_value());
  ASSERT_EQ(out.exclude_O.size(), 1u);
  out = again.Step(map, {Answer(*out.request_id, PathAnswer::Status::kUnreachable)});
  ASSERT_TRUE(out.request_id.has_value()) << out.reason;
  EXPECT_EQ(again.explorer.state(), ExplorerState::kAwaitingPath);
  EXPECT_TRUE(out.exclude_O.empty());
  EXPECT_EQ(again.explorer.stats().deferrals_ended, 1u);
  EXPECT_EQ(again.explorer.stats().paths_unreachable, 1u);
  // That answer does not count towards the end, and the small frontier is flown now.
  again.Step(map, {Answer(*out.request_id, PathAnswer::Status::kFound, small)});
  EXPECT_EQ(again.explorer.state(), ExplorerState::kGlobal);
  for (int i = 0; i < 100 && again.explorer.state() == ExplorerState::kGlobal; ++i) {
    again.Step(map);
  }
  EXPECT_EQ(again.explorer.state(), ExplorerState::kLocal);
  EXPECT_NEAR((again.pose.position() - Vector3d(3.0, 0.0, 0.0)).norm(), 0.0,
              config.follower.arrival_radius_m);
  EXPECT_EQ(again.explorer.stats().frontiers_deferred, 1u);
}

TEST(Explorer, AnUnansweredRequestIsSentAgain) {
  const test::FakeMap map = ObservedHall();
  Flight run;
  const uint64_t first = run.UntilRequest(map);
  ASSERT_NE(first, 0u);
  const uint64_t second = run.UntilRequest(map, 40);  // 2 s timeout at 0.1 s steps
  EXPECT_GT(second, first);
  EXPECT_EQ(run.explorer.stats().path_requests, 2u);
}

TEST(Explorer, ASlowAnswerIsAwaitedOnTheMoveBackAlongTheTrajectory) {
  const test::FakeMap map = ObservedHall();
  Flight run;
  // First fly 8 m along x, so that there is a trajectory to go back along.
  const uint64_t first = run.UntilRequest(map);
  ASSERT_NE(first, 0u);
  run.Step(
      map,
      {Answer(first, PathAnswer::Status::kFound,
              {{std::nullopt, Vector3d(8.0, 0.0, 0.0)}, {std::nullopt, Vector3d(8.0, 1.0, 0.0)}})});
  const uint64_t id = run.UntilRequest(map, 400);
  ASSERT_NE(id, 0u);
  ASSERT_GT(run.pose.position().x(), 7.0);
  const double budget = ExplorerConfig{}.await_budget_s;
  ExplorerOutput out;
  for (int i = 0; i < static_cast<int>(std::lround(budget / 0.1)); ++i) {
    out = run.Step(map);
    EXPECT_TRUE(out.hold) << "within the budget the robot waits where it is (step " << i << ")";
  }
  // Then it sets off back along its trajectory (the test's vehicle jumps to the target).
  const Vector3d at_budget = run.pose.position();
  out = run.Step(map);
  EXPECT_FALSE(out.hold) << out.reason;
  EXPECT_EQ(out.reason, "awaiting a path, backing along the trajectory");
  EXPECT_EQ(run.explorer.state(), ExplorerState::kAwaitingPath);
  EXPECT_GT((run.pose.position() - at_budget).norm(), 1.0);
  // The answer, when it comes, is flown as always.
  run.Step(
      map,
      {Answer(id, PathAnswer::Status::kFound,
              {{std::nullopt, Vector3d(0.0, 5.0, 0.0)}, {std::nullopt, Vector3d(0.0, 6.0, 0.0)}})});
  EXPECT_EQ(run.explorer.state(), ExplorerState::kGlobal);
  EXPECT_EQ(run.explorer.stats().paths_found, 2u);
}

TEST(Explorer, TheCollisionGuardStopsInFrontOfANewObstacle) {
  test::FakeMap map = ObservedHall();
  Flight run;
  const uint64_t id = run.UntilRequest(map);
  ASSERT_NE(id, 0u);
  run.Step(map,
           {Answer(id, PathAnswer::Status::kFound, {{std::nullopt, Vector3d(8.0, 0.0, 0.0)}})});
  // A wall appears across the way before the robot sets off.
  test::FakeMap blocked = map;
  blocked.AddObstacle({4.0, -10.0, -2.0}, {4.5, 10.0, 2.0});
  ExplorerOutput out = run.Step(map);  // sets off towards (8, 0, 0)
  ASSERT_FALSE(out.hold);
  run.pose = Pose4Dof(Vector3d(1.0, 0.0, 0.0), 0.0);  // on its way
  out = run.Step(blocked);
  EXPECT_EQ(run.explorer.stats().guard_stops, 1u);
  EXPECT_EQ(run.explorer.state(), ExplorerState::kLocal);
  EXPECT_LT(out.target_O.position().x(), 4.0 - 1.0);
}

// A waypoint the window sees inside a wall (a drifted submap's vertex) blocks the path; the
// replan asks the path search to avoid it, and every request after does, until a path has been
// flown to its end.
TEST(Explorer, RequestsAvoidBlockedWaypointsUntilAPathIsFlown) {
  test::FakeMap map = ObservedHall();
  map.AddObstacle({4.0, -10.0, -2.0}, {4.5, 10.0, 2.0});
  Flight run(NoDetours());
  const uint64_t id = run.UntilRequest(map);
  ASSERT_NE(id, 0u);
  const Vector3d in_wall(4.2, 0.0, 0.0);
  run.Step(map, {Answer(id, PathAnswer::Status::kFound,
                        {{std::nullopt, in_wall}, {std::nullopt, Vector3d(4.2, 1.0, 0.0)}})});
  ASSERT_EQ(run.explorer.state(), ExplorerState::kGlobal);
  ExplorerOutput out = run.Step(map);
  ASSERT_TRUE(out.request_id.has_value()) << out.reason;
  ASSERT_EQ(out.avoid_O.size(), 1u);
  EXPECT_EQ(out.avoid_O[0], in_wall);
  EXPECT_EQ(run.explorer.stats().avoided, 1u);
  // A path on this side of the wall, flown to its end: the list is cleared.
  const Vector3d free_end = run.pose.position() + Vector3d(0.0, 1.0, 0.0);
  run.Step(map, {Answer(*out.request_id, PathAnswer::Status::kFound,
                        {{std::nullopt, free_end}, {std::nullopt, free_end}})});
  for (int i = 0; i < 5 && run.explorer.state() == ExplorerState::kGlobal; ++i) run.Step(map);
  ASSERT_EQ(run.explorer.state(), ExplorerState::kLocal);
  ExplorerOutput later;
  for (int i = 0; i < 100 && !later.request_id; ++i) later = run.Step(map);
  ASSERT_TRUE(later.request_id.has_value());
  EXPECT_TRUE(later.avoid_O.empty());
}

// With detours (the default), the same path runs round the wall's end through the window,
// without a replan, and ends beyond it.
TEST(Explorer, FliesADetourWhereTheWindowShowsAWayRoundABlockedPath) {
  test::FakeMap map = ObservedHall();
  map.AddObstacle({4.0, -10.0, -2.0}, {4.5, 10.0, 2.0});
  Flight run;
  const uint64_t id = run.UntilRequest(map);
  ASSERT_NE(id, 0u);
  // Through the wall to (8, 0, 0), then the frontier point beyond.
  run.Step(map, {Answer(id, PathAnswer::Status::kFound,
                        {{std::nullopt, Vector3d(4.2, 0.0, 0.0)},
                         {std::nullopt, Vector3d(8.0, 0.0, 0.0)},
                         {std::nullopt, Vector3d(9.0, 0.0, 0.0)}})});
  ASSERT_EQ(run.explorer.state(), ExplorerState::kGlobal);
  for (int i = 0; i < 100 && run.explorer.state() == ExplorerState::kGlobal; ++i) {
    const Vector3d from = run.pose.position();
    const ExplorerOutput out = run.Step(map);
    EXPECT_FALSE(out.request_id.has_value()) << out.reason;
    // The test's vehicle jumps to the target: every jump must be one the window allows.
    EXPECT_TRUE(map.SegmentTraversable(from, run.pose.position(), 0.6))
        << from.transpose() << " -> " << run.pose.position().transpose();
  }
  EXPECT_EQ(run.explorer.state(), ExplorerState::kLocal);
  EXPECT_EQ(run.explorer.stats().replans, 0u);
  EXPECT_GE(run.explorer.stats().detours, 1u);
  EXPECT_NEAR((run.pose.position() - Vector3d(8.0, 0.0, 0.0)).norm(), 0.0,
              ExplorerConfig{}.follower.arrival_radius_m);
}

// Climbs from kClimbStart: the hall observed only up to 0.3 m above it, so the way up is unseen.
const Vector3d kClimbStart(0.0, 0.0, -1.0);
test::FakeMap ObservedBelowTheClimb() {
  test::FakeMap low;
  low.AddObserved({-40.0, -40.0, -20.0}, {40.0, 40.0, kClimbStart.z() + 0.3});
  low.AddObstacle({-40.0, -40.0, -20.0}, {40.0, 40.0, -2.0});
  return low;
}

// Explores the hall until it asks for a path, answers with one to `top` (and a frontier point
// beyond it) and puts the robot at kClimbStart facing +x; true when the explorer flies it.
bool StartClimb(Flight& run, const test::FakeMap& hall, const Vector3d& top) {
  const uint64_t id = run.UntilRequest(hall);
  if (id == 0) return false;
  run.Step(hall, {Answer(id, PathAnswer::Status::kFound,
                         {{std::nullopt, top}, {std::nullopt, top + Vector3d(1.0, 0.0, 0.0)}})});
  run.pose = Pose4Dof(kClimbStart, 0.0);
  return run.explorer.state() == ExplorerState::kGlobal;
}

// A path up a slope steeper than the lidar sees ahead (7.5 degrees): the robot turns on the spot
// until the line of flight is in view, then flies it at that yaw; where the window has observed
// the way, it turns while flying instead.
TEST(Explorer, TurnsToSeeASteepClimbBeforeFlyingIt) {
  const test::FakeMap hall = ObservedHall();
  const test::FakeMap low = ObservedBelowTheClimb();
  const Vector3d top(5.0, 0.0, 0.5);  // 16.7 degrees up along +x
  const Vector3d way = top - kClimbStart;
  const FlightView view(ExplorerConfig{}.lidar, ExplorerConfig{}.view_margin_deg);
  Flight run;
  ASSERT_TRUE(StartClimb(run, hall, top));
  ExplorerOutput out = run.Step(low);
  ASSERT_FALSE(out.hold);
  EXPECT_EQ(out.target_O.position(), kClimbStart);
  EXPECT_TRUE(view.Sees(out.target_O.yaw(), way));
  EXPECT_GT(std::abs(out.target_O.yaw()), 60.0 * kDegToRad);
  EXPECT_EQ(run.explorer.stats().view_turns, 1u);
  // Turned (the test's vehicle turns at once): it flies the climb at that yaw.
  out = run.Step(low);
  EXPECT_EQ(out.target_O.position(), top);
  EXPECT_TRUE(view.Sees(out.target_O.yaw(), way));
  EXPECT_EQ(run.explorer.stats().view_turns, 1u);

  // The same climb where the window has observed the way: no stop to turn.
  Flight observed;
  ASSERT_TRUE(StartClimb(observed, hall, top));
  out = observed.Step(hall);
  EXPECT_EQ(out.target_O.position(), top);
  EXPECT_TRUE(view.Sees(out.target_O.yaw(), way));
  EXPECT_EQ(observed.explorer.stats().view_turns, 0u);
}

// A path up a slope no yaw lets the lidar see (45 degrees; behind the body the band ends at
// 37.5), through space the window has not observed: the robot turns as far as it helps, then
// gives the path up and asks for another, as for a blocked one.
TEST(Explorer, DoesNotFlyBlindUpAClimbTooSteepToSee) {
  const test::FakeMap hall = ObservedHall();
  const test::FakeMap low = ObservedBelowTheClimb();
  const Vector3d top(1.5, 0.0, 0.5);
  Flight run;
  ASSERT_TRUE(StartClimb(run, hall, top));
  ExplorerOutput out = run.Step(low);  // turns to face away from the climb
  EXPECT_EQ(out.target_O.position(), kClimbStart);
  EXPECT_NEAR(std::abs(out.target_O.yaw()), std::numbers::pi, 1e-9);
  out = run.Step(low);
  ASSERT_TRUE(out.request_id.has_value());
  EXPECT_EQ(run.explorer.state(), ExplorerState::kAwaitingPath);
  EXPECT_EQ(run.explorer.stats().blind_paths, 1u);
  EXPECT_EQ(run.explorer.stats().replans, 1u);
  EXPECT_NE(out.reason.find("more steeply than the lidar sees"), std::string::npos) << out.reason;
  // The replan avoids the waypoint it gave up.
  ASSERT_EQ(out.avoid_O.size(), 1u);
  EXPECT_EQ(out.avoid_O[0], top);
  // Observed, the same climb is flown.
  run.Step(hall, {Answer(*out.request_id, PathAnswer::Status::kFound,
                         {{std::nullopt, top}, {std::nullopt, top + Vector3d(1.0, 0.0, 0.0)}})});
  out = run.Step(hall);
  EXPECT_EQ(out.target_O.position(), top);
}

// Tunnels, seed 4, moderate drift: the next waypoint 0.57 m up a 36.5 degree climb no yaw lets
// the lidar see, the way unobserved but inside the clearing sphere. The sphere lets the robot
// start; it is not a view of the way: the path is given up as blind. Observed, it is flown.
TEST(Explorer, TheClearingSphereDoesNotCountAsHavingSeenTheWay) {
  const test::FakeMap hall = ObservedHall();
  test::FakeMap low = ObservedBelowTheClimb();
  low.SetClearingSphere(kClimbStart, ExplorerConfig{}.clearing_radius_m);
  const double climb = 36.5 * kDegToRad;
  const Vector3d top = kClimbStart + 0.57 * Vector3d(std::cos(climb), 0.0, std::sin(climb));
  ASSERT_TRUE(low.SegmentTraversable(kClimbStart, top, ExplorerConfig{}.guard_radius_m));
  Flight run;
  ASSERT_TRUE(StartClimb(run, hall, top));
  ExplorerOutput out = run.Step(low);  // turns as far as it helps: facing away
  EXPECT_EQ(out.target_O.position(), kClimbStart);
  EXPECT_NEAR(std::abs(out.target_O.yaw()), std::numbers::pi, 1e-9);
  out = run.Step(low);
  ASSERT_TRUE(out.request_id.has_value());
  EXPECT_EQ(run.explorer.stats().blind_paths, 1u);

  Flight observed;
  ASSERT_TRUE(StartClimb(observed, hall, top));
  out = observed.Step(hall);
  EXPECT_EQ(out.target_O.position(), top);
  EXPECT_EQ(observed.explorer.stats().view_turns, 0u);
}

// The way ahead runs on past a short first segment: 0.4 m up 16.7 degrees (a yaw sees it) to a
// waypoint inside the observed space, then on up the climb where nothing is observed. The
// robot turns to see the way before it flies, as it does for a long segment.
TEST(Explorer, TheWayAheadRunsPastTheTarget) {
  const test::FakeMap hall = ObservedHall();
  test::FakeMap low = ObservedBelowTheClimb();
  const Vector3d dir = Vector3d(5.0, 0.0, 1.5).normalized();  // 16.7 degrees up along +x
  const Vector3d near = kClimbStart + 0.4 * dir;              // observed (below +0.3 m)
  ASSERT_TRUE(low.SegmentObservedFree(kClimbStart, near, ExplorerConfig{}.guard_radius_m));
  Flight run;
  const uint64_t id = run.UntilRequest(hall);
  ASSERT_NE(id, 0u);
  run.Step(hall, {Answer(id, PathAnswer::Status::kFound,
                         {{std::nullopt, near},
                          {std::nullopt, kClimbStart + 5.0 * dir},
                          {std::nullopt, kClimbStart + 6.0 * dir}})});
  run.pose = Pose4Dof(kClimbStart, 0.0);
  ASSERT_EQ(run.explorer.state(), ExplorerState::kGlobal);
  // Between the robot and the far waypoints the window sees nothing: the follower's target is
  // the near one (the far ones are in reach only optimistically, the near one is observed).
  const ExplorerOutput out = run.Step(low);
  ASSERT_FALSE(out.hold);
  EXPECT_EQ(out.target_O.position(), kClimbStart);
  EXPECT_EQ(run.explorer.stats().view_turns, 1u);
}

// A 4 m wide, 3 m tall corridor along +x, and with `bend` one that turns left into +y at
// x = 10, observed up to 3 m beyond the farthest x and y the robot reached (a crude sensor),
// flown by a vehicle that moves at most 0.1 m per step and turns at once. Returns the explorer's
// stats after `steps` steps and the farthest point reached; every handover (a new local target
// while the previous one is farther than reached_distance_m) is checked on the way: close to the
// viewpoint, turning by at most handover_max_turn_deg, the chord to the next one traversable.
struct CorridorFlight {
  ExplorerStats stats;
  Vector3d reached = Vector3d::Zero();
  uint64_t sharp_handovers = 0;  // turning by more than 45 degrees
};

CorridorFlight FlyTheCorridor(const ExplorerConfig& config, int steps, bool bend) {
  test::FakeMap map;
  const double end_x = bend ? 12.0 : 100.0;
  map.AddObstacle({-10.0, -10.0, -5.0}, {100.0, -2.0, 5.0});
  map.AddObstacle({-10.0, 2.0, -5.0}, {bend ? 8.0 : 100.0, 100.0, 5.0});
  map.AddObstacle({end_x, -10.0, -5.0}, {end_x + 10.0, 100.0, 5.0});
  map.AddObstacle({-10.0, -10.0, -5.0}, {100.0, 100.0, -1.5});
  map.AddObstacle({-10.0, -10.0, 1.5}, {100.0, 100.0, 5.0});
  map.AddObstacle({-10.0, -10.0, -5.0}, {-2.0, 100.0, 5.0});
  Explorer explorer(config, 1);
  Pose4Dof pose;
  SimTime now = SimTime::Zero();
  const std::map<uint32_t, Pose4Dof> poses;
  bool has_target = false;
  Vector3d target = Vector3d::Zero();
  CorridorFlight flight;
  for (int i = 0; i < steps; ++i) {
    flight.reached = flight.reached.cwiseMax(pose.position());
    map.ClearObserved();
    map.AddObserved({-10.0, -10.0, -5.0},
                    {flight.reached.x() + 3.0, flight.reached.y() + 3.0, 5.0});
    map.SetClearingSphere(pose.position(), config.clearing_radius_m);
    const ExplorerOutput out =
        explorer.Step({.now = now, .T_O_B = pose, .submap_poses = &poses, .answers = {}}, map);
    now += SimTime::FromSeconds(0.1);
    if (out.hold) {
      has_target = false;
      continue;
    }
    const Vector3d next = out.target_O.position();
    if (has_target && next != target && explorer.state() == ExplorerState::kLocal &&
        (target - pose.position()).norm() > config.reached_distance_m) {
      EXPECT_LE((target - pose.position()).norm(), config.handover_distance_m + 1e-9);
      const Vector3d in = target - pose.position();
      const Vector3d out_dir = next - target;
      const double cos_turn = in.dot(out_dir) / (in.norm() * out_dir.norm());
      EXPECT_GE(cos_turn, std::cos(config.handover_max_turn_deg * kDegToRad) - 1e-9)
          << "a handover turned too sharply at step " << i;
      EXPECT_TRUE(map.SegmentTraversable(pose.position(), next, config.local.robot_radius_m))
          << "a handover cut a corner through an obstacle at step " << i;
      if (cos_turn < std::cos(45.0 * kDegToRad)) ++flight.sharp_handovers;
    }
    has_target = true;
    target = next;
    const Vector3d step = next - pose.position();
    const Vector3d moved = step.norm() <= 0.1 ? step : Vector3d(0.1 * step.normalized());
    pose = Pose4Dof(pose.position() + moved, out.target_O.yaw());
  }
  flight.stats = explorer.stats();
  return flight;
}

TEST(Explorer, PicksTheNextViewpointOnTheApproachWithoutCuttingSharpCorners) {
  ExplorerConfig config;
  const ExplorerStats through = FlyTheCorridor(config, 300, false).stats;
  EXPECT_GT(through.local_targets, 5u);
  EXPECT_GT(through.handovers, 0u);
  EXPECT_LE(through.handovers, through.local_targets);
  config.handover_distance_m = 0.0;  // stop at every viewpoint
  const ExplorerStats stopping = FlyTheCorridor(config, 300, false).stats;
  EXPECT_GT(stopping.local_targets, 5u);
  EXPECT_EQ(stopping.handovers, 0u);
  std::cout << "corridor, 30 s: " << through.local_targets << " local targets, "
            << through.handovers << " handed over; without handover " << stopping.local_targets
            << std::endl;
}

TEST(Explorer, FliesOnAroundACornerOnlyWhereTheChordIsFree) {
  const CorridorFlight flight = FlyTheCorridor(ExplorerConfig{}, 600, true);
  EXPECT_GT(flight.reached.y(), 8.0) << "the robot did not get round the corner";
  EXPECT_GT(flight.stats.handovers, 0u);
  std::cout << "bent corridor, 60 s: " << flight.stats.local_targets << " local targets, "
            << flight.stats.handovers << " handed over, " << flight.sharp_handovers
            << " of them turning by more than 45 degrees" << std::endl;
}

TEST(Explorer, ConfigValidationNamesTheField) {
  ExplorerConfig config;
  config.speed_mps = 0.0;
  config.local.robot_radius_m = -1.0;
  const ConfigErrors errors = ValidateConfig(config, "explore");
  ASSERT_GE(errors.errors().size(), 2u) << errors.ToString();
  EXPECT_NE(errors.ToString().find("explore.speed_mps"), std::string::npos) << errors.ToString();
  EXPECT_NE(errors.ToString().find("explore.local.robot_radius_m"), std::string::npos);
  // The guard may not be wider than the narrowest flight.
  ExplorerConfig wide_guard;
  wide_guard.guard_radius_m = wide_guard.follower.squeeze_radius_m + 0.1;
  const ConfigErrors guard_errors = ValidateConfig(wide_guard, "explore");
  ASSERT_EQ(guard_errors.errors().size(), 1u) << guard_errors.ToString();
  EXPECT_EQ(guard_errors.errors()[0].path, "explore.guard_radius_m");
}

}  // namespace
}  // namespace glocal::planning
