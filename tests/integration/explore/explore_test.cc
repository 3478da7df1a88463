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
    std::vector<std::string> argv = {"run", Mission("room"), "--no-progress", "--out",
                                     out.string()};
    // The second run also writes the planner's trace, which must not change what it does.
    if (std::string(name) == "second")
      argv.insert(argv.end(), {"--set", "components.planning.trace=true"});
    const Finished f = RunLauncher(argv, dir.path(), name);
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

  // The trace: a header, then one row per command the planner sent, the reason quoted last.
  EXPECT_FALSE(fs::exists(dir.path() / "first" / "planning_trace.csv"));
  std::ifstream trace(dir.path() / "second" / "planning_trace.csv");
  ASSERT_TRUE(trace) << "no planning_trace.csv";
  std::string line;
  ASSERT_TRUE(std::getline(trace, line));
  EXPECT_EQ(line.rfind("t_s,state,x_O,y_O,z_O,yaw,", 0), 0u) << line;
  int rows = 0;
  std::string last_state;
  while (std::getline(trace, line)) {
    ++rows;
    std::vector<std::string> fields;
    std::istringstream s(line);
    std::string field;
    for (int i = 0; i < 15 && std::getline(s, field, ','); ++i) fields.push_back(field);
    std::getline(s, field);
    ASSERT_EQ(fields.size(), 15u) << line;
    EXPECT_TRUE(field.size() >= 2 && field.front() == '"' && field.back() == '"') << line;
    EXPECT_GT(std::stod(fields[0]), 0.0) << line;
    if (!fields[11].empty()) {  // the window distance
      EXPECT_GE(std::stod(fields[11]), 0.0) << line;
    }
    const double unobserved = std::stod(fields[14]);
    EXPECT_TRUE(unobserved >= 0.0 && unobserved <= 1.0) << line;
    last_state = fields[1];
  }
  EXPECT_EQ(rows, planners[1]["commands"].get<int>());
  EXPECT_EQ(last_state, "finished");
}

}  // namespace
}  // namespace glocal_test
