// The closed loop: the shipped room mission (simulator, sliding window, global map, frontier
// service, exploration planner and evaluator as separate processes, lockstep) explores the room
// on its own, ends the run when no reachable frontier is left, never collides, and the same seed
// flies the same trajectory again.

#include "launcher_process.h"

namespace glocal_test {
namespace {

TEST(ExploreRun, TheRoomIsExploredFinishedWithoutCollisionTheSameEveryRun) {
  TempDir dir("explore_room");
  std::vector<nlohmann::json> evaluations, planners;
  for (const char* name : {"first", "second"}) {
    const fs::path out = dir.path() / name;
    const Finished f = RunLauncher({"run", Mission("room"), "--no-progress", "--out", out.string()},
                                   dir.path(), name);
    ASSERT_EQ(f.exit_code, 0) << f.err;
    evaluations.push_back(ReadJson(out / "components" / "evaluation.json")["node"]["metrics"]);
    planners.push_back(ReadJson(out / "components" / "planning.json")["node"]);
    ASSERT_TRUE(evaluations.back().is_object()) << f.err;
    ASSERT_TRUE(planners.back().is_object()) << f.err;
  }
  const nlohmann::json& m = evaluations[0];
  const nlohmann::json& p = planners[0];
  EXPECT_TRUE(m["finished"].get<bool>()) << m.dump(2) << p.dump(2);
  EXPECT_GE(m["coverage_reachable_percent"].get<double>(), 95.0) << m.dump(2);
  EXPECT_EQ(m["collisions"].get<int>(), 0) << m.dump(2);
  EXPECT_EQ(p["state"], "finished") << p.dump(2);
  // It planned locally and asked the frontier service at least once before finishing.
  EXPECT_GT(p["local_targets"].get<int>(), 0);
  EXPECT_GT(p["path_requests"].get<int>(), 0);
  // The run ended when exploration did, well before the mission's 180 s.
  EXPECT_LT(m["t90_s"].get<double>(), 60.0) << m.dump(2);
  // Lockstep: the same seed flies the same trajectory.
  EXPECT_EQ(evaluations[1]["trajectory_hash"], m["trajectory_hash"]);
  EXPECT_EQ(planners[1]["local_targets"], p["local_targets"]);
}

}  // namespace
}  // namespace glocal_test
