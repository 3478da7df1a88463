// The frontier service in lockstep runs with the simulator, the sliding window and the global
// map: it assembles the window's submaps, computes their candidates and skeletons, follows the
// submap poses and publishes the frontier set; two runs of the same mission give the same set.

#include <fstream>

#include "launcher_process.h"

namespace glocal_test {
namespace {

// The maze's first 40 s at moderate drift: a partly explored maze, so frontiers must be left.
fs::path WriteMission(const fs::path& dir) {
  const fs::path file = dir / "frontiers_maze.yaml";
  std::ofstream(file) << "name: frontiers_maze\n"
                      << "seed: 2\n"
                      << "drift: moderate\n"
                      << "world: " << World("maze") << "\n"
                      << "clock: {mode: lockstep, step_period_s: 0.1, duration_s: 40.0}\n"
                      << "processes:\n"
                      << "  - component: sensing\n"
                      << "  - component: sliding_window\n"
                      << "  - component: submaps\n"
                      << "  - component: frontiers\n"
                      << "  - component: planning\n"
                      << "components:\n"
                      << "  planning:\n"
                      << "    planner: route\n"
                      << "    end_run_when_done: false\n";
  return file;
}

TEST(FrontiersRun, MazeFlightHasFrontiersTheSameInEveryRun) {
  TempDir dir("frontiers_maze");
  const fs::path mission = WriteMission(dir.path());
  std::vector<nlohmann::json> runs;
  for (const char* name : {"first", "second"}) {
    const fs::path out = dir.path() / name;
    const Finished f = RunLauncher(
        {"run", mission.string(), "--no-progress", "--out", out.string()}, dir.path(), name);
    ASSERT_EQ(f.exit_code, 0) << f.err;
    runs.push_back(ReadJson(out / "components" / "frontiers.json")["node"]);
    ASSERT_TRUE(runs.back().is_object());
  }
  const nlohmann::json& a = runs[0];
  // Submaps are cut at 6, 12, ..., 36 s; the set is updated every simulated second.
  EXPECT_EQ(a["submaps"].get<int>(), 6) << a.dump(2);
  EXPECT_EQ(a["assembler"]["invalid"].get<int>(), 0);
  EXPECT_GE(a["updates"].get<int>(), 39);
  EXPECT_EQ(a["published"], a["updates"]);
  EXPECT_GT(a["last_set"]["clusters"].get<int>(), 0) << a.dump(2);
  EXPECT_FALSE(a["last_set"]["explored"].get<bool>());
  EXPECT_GT(a["last_set"]["candidates"].get<int>(), a["last_set"]["active"].get<int>());
  EXPECT_GT(a["last_set"]["pose_version"].get<int>(), 0);
  EXPECT_GT(a["skeleton_vertices"].get<int>(), 0);
  // Lockstep: the same frontiers, bit for bit.
  EXPECT_EQ(runs[1]["frontiers_hash"], a["frontiers_hash"]);
  EXPECT_EQ(runs[1]["last_set"], a["last_set"]);
}

}  // namespace
}  // namespace glocal_test
