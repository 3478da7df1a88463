#include "glocal/planning/window_search.h"

#include <gtest/gtest.h>

#include <vector>

#include "fake_map.h"

namespace glocal::planning {
namespace {

using Eigen::Vector3d;

// An observed 20 x 20 x 3 m hall with a wall across x in [-1, 1] for y < 6 (pass at y > 6).
test::FakeMap Hall() {
  test::FakeMap map;
  map.AddObserved({-10.0, -10.0, -1.5}, {10.0, 10.0, 1.5});
  map.AddObstacle({-10.0, -10.0, -2.5}, {10.0, 10.0, -1.5});  // floor
  map.AddObstacle({-10.0, -10.0, 1.5}, {10.0, 10.0, 2.5});    // ceiling
  map.AddObstacle({-1.0, -10.0, -1.5}, {1.0, 6.0, 1.5});
  return map;
}

// Every leg from the start on is free at the radius.
void ExpectFlyable(const test::FakeMap& map, const Vector3d& start, const Detour& detour,
                   double radius) {
  Vector3d from = start;
  double length = 0.0;
  for (const Vector3d& p : detour.points_O) {
    EXPECT_TRUE(map.SegmentTraversable(from, p, radius))
        << "(" << from.transpose() << ") -> (" << p.transpose() << ")";
    length += (p - from).norm();
    from = p;
  }
  EXPECT_NEAR(length, detour.length_m, 1e-9);
}

TEST(FindDetour, GoesAroundTheWallToTheGoalsReach) {
  const test::FakeMap map = Hall();
  const Vector3d start(-5.0, 0.0, 0.0);
  const std::vector<DetourGoal> goals = {{{5.0, 0.0, 0.0}, 0.0}};
  const DetourParams params{.radius_m = 0.6, .comfort_m = 0.8, .reach_m = 1.5};
  const DetourSearch search = FindDetour(map, start, goals, params);
  ASSERT_TRUE(search.detour);
  const Detour& d = *search.detour;
  EXPECT_EQ(d.goal, 0u);
  ASSERT_FALSE(d.points_O.empty());
  EXPECT_LE((d.points_O.back() - goals[0].p_O).norm(), params.reach_m);
  ExpectFlyable(map, start, d, params.radius_m);
  // Around the wall's end (y >= 6.6 at the radius): no shorter than the two straight legs via
  // that corner to the goal's reach, and shortened, so not much longer.
  const Vector3d corner(0.0, 6.6, 0.0);
  const double lower = (corner - start).norm() + (goals[0].p_O - corner).norm() - params.reach_m;
  EXPECT_GE(d.length_m, lower - 0.2);
  EXPECT_LE(d.length_m, lower + 2.0);
  EXPECT_LE(d.points_O.size(), 4u);
  EXPECT_GT(search.expansions, 0u);
  // Deterministic.
  const DetourSearch again = FindDetour(map, start, goals, params);
  ASSERT_TRUE(again.detour);
  EXPECT_EQ(again.detour->points_O, d.points_O);
  EXPECT_EQ(again.expansions, search.expansions);
}

TEST(FindDetour, PrefersTheGoalWithTheShorterWayOn) {
  const test::FakeMap map = Hall();
  const Vector3d start(-5.0, 0.0, 0.0);
  const DetourParams params{.radius_m = 0.6, .comfort_m = 0.8, .reach_m = 1.0};
  // Goal 0 is near the start but the path runs on 30 m from it; goal 1 is the path's end.
  const std::vector<DetourGoal> goals = {{{-5.0, -3.0, 0.0}, 30.0}, {{-2.0, 3.0, 0.0}, 0.0}};
  const DetourSearch search = FindDetour(map, start, goals, params);
  ASSERT_TRUE(search.detour);
  EXPECT_EQ(search.detour->goal, 1u);
  EXPECT_LE((search.detour->points_O.back() - goals[1].p_O).norm(), params.reach_m);
  // With the way on from goal 0 short, goal 0 wins.
  const std::vector<DetourGoal> near_first = {{{-5.0, -3.0, 0.0}, 1.0}, {{-2.0, 3.0, 0.0}, 0.0}};
  const DetourSearch other = FindDetour(map, start, near_first, params);
  ASSERT_TRUE(other.detour);
  EXPECT_EQ(other.detour->goal, 0u);
}

TEST(FindDetour, NoneWhereTheGoalIsWalledInOrTheSearchRunsOut) {
  test::FakeMap map = Hall();
  // A closed box around (5, 0, 0).
  map.AddObstacle({3.0, -2.0, -1.5}, {3.4, 2.0, 1.5});
  map.AddObstacle({6.6, -2.0, -1.5}, {7.0, 2.0, 1.5});
  map.AddObstacle({3.0, -2.4, -1.5}, {7.0, -2.0, 1.5});
  map.AddObstacle({3.0, 2.0, -1.5}, {7.0, 2.4, 1.5});
  const Vector3d start(-5.0, 0.0, 0.0);
  const std::vector<DetourGoal> goals = {{{5.0, 0.0, 0.0}, 0.0}};
  const DetourSearch walled =
      FindDetour(map, start, goals, {.radius_m = 0.6, .comfort_m = 0.8, .reach_m = 1.0});
  EXPECT_FALSE(walled.detour);
  // The goal open again, but too few expansions to get around the wall.
  const DetourSearch short_search =
      FindDetour(Hall(), start, goals,
                 {.radius_m = 0.6, .comfort_m = 0.8, .reach_m = 1.0, .max_expansions = 50});
  EXPECT_FALSE(short_search.detour);
  EXPECT_LE(short_search.expansions, 51u);
  // Already in reach: nothing to fly.
  const std::vector<DetourGoal> near = {{{-4.5, 0.0, 0.0}, 0.0}};
  const DetourSearch here = FindDetour(Hall(), start, near, {.radius_m = 0.6, .reach_m = 1.0});
  ASSERT_TRUE(here.detour);
  EXPECT_TRUE(here.detour->points_O.empty());
  EXPECT_EQ(here.detour->length_m, 0.0);
}

}  // namespace
}  // namespace glocal::planning
