// The submaps process in lockstep runs with the simulator and the sliding window: it collects the
// window's submaps, keeps them in its pose graph, persists them, and after a SIGKILL mid-flight
// the launcher restarts it and it resumes from what it persisted: the run ends with the same
// submaps and the same poses, bit for bit, as an uninterrupted run.

#include <fstream>
#include <thread>

#include "launcher_process.h"

namespace glocal_test {
namespace {

// The maze's first 60 s at moderate drift (the poses then have something to correct).
fs::path WriteMission(const fs::path& dir) {
  const fs::path file = dir / "submaps_restart.yaml";
  std::ofstream(file) << "name: submaps_restart\n"
                      << "seed: 3\n"
                      << "drift: moderate\n"
                      << "world: " << World("maze") << "\n"
                      << "clock: {mode: lockstep, step_period_s: 0.1, duration_s: 60.0}\n"
                      << "processes:\n"
                      << "  - component: sensing\n"
                      << "  - component: sliding_window\n"
                      << "  - component: submaps\n"
                      << "    on_exit: restart\n"
                      << "  - component: planning\n"
                      << "components:\n"
                      << "  planning:\n"
                      << "    planner: route\n"
                      << "    end_run_when_done: false\n";
  return file;
}

size_t SubmapFiles(const fs::path& dir) {
  size_t n = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.starts_with("submap_") && name.ends_with(".bin")) ++n;
  }
  return n;
}

TEST(SubmapsRun, RestartAfterSigkillResumesWithTheSameSubmapsAndPoses) {
  TempDir dir("submaps_restart");
  const fs::path mission = WriteMission(dir.path());

  const fs::path plain = dir.path() / "plain";
  const Finished f = RunLauncher({"run", mission.string(), "--no-progress", "--out", plain.string()},
                                 dir.path(), "plain");
  ASSERT_EQ(f.exit_code, 0) << f.err;
  const nlohmann::json a = ReadJson(plain / "components" / "submaps.json")["node"];
  ASSERT_TRUE(a.is_object());
  // Cut at 6, 12, ..., 54 s; every one assembled, added and persisted.
  EXPECT_EQ(a["submaps"].get<int>(), 9) << a.dump(2);
  EXPECT_EQ(SubmapFiles(plain / "submaps"), 9u);
  EXPECT_GE(a["registration_pairs"].get<int>(), 8);
  EXPECT_EQ(a["assembler"]["invalid"].get<int>(), 0);
  EXPECT_TRUE(fs::exists(plain / "submaps" / "pose_graph.bin"));
  EXPECT_TRUE(fs::exists(plain / "maps" / "global_mesh.ply"));

  // The same run, with the submaps process killed once it has persisted a few submaps.
  const fs::path killed = dir.path() / "killed";
  Child launcher = Start({Launcher(), "run", mission.string(), "--no-progress", "--out",
                          killed.string()},
                         dir.path(), "killed");
  LauncherGuard guard{launcher.pid};
  ASSERT_TRUE(WaitUntil([&] { return SubmapFiles(killed / "submaps") >= 3; },
                        std::chrono::minutes(5)))
      << "no submaps persisted";
  std::vector<pid_t> submaps = ProcessesMatching({"glocal_submaps", killed.string()});
  ASSERT_EQ(submaps.size(), 1u);
  ASSERT_EQ(kill(submaps[0], SIGKILL), 0);
  const std::optional<int> status = WaitExit(launcher.pid, std::chrono::minutes(10));
  ASSERT_TRUE(status.has_value()) << "the killed run did not end";
  guard.pid = -1;
  ASSERT_EQ(ExitCode(*status), 0) << ReadFile(launcher.err);

  const nlohmann::json run = ReadJson(killed / "summary.json");
  ASSERT_TRUE(run.is_object());
  const nlohmann::json b = ReadJson(killed / "components" / "submaps.json")["node"];
  ASSERT_TRUE(b.is_object());
  EXPECT_GE(b["restored_submaps"].get<int>(), 3) << b.dump(2);
  EXPECT_EQ(b["submaps"], a["submaps"]);
  EXPECT_EQ(b["pose_version"], a["pose_version"]);
  EXPECT_EQ(b["poses_hash"], a["poses_hash"]) << "the poses after recovery differ";
  // Every persisted submap is the same file in both runs.
  for (const auto& e : fs::directory_iterator(plain / "submaps")) {
    const fs::path other = killed / "submaps" / e.path().filename();
    ASSERT_TRUE(fs::exists(other)) << other;
    if (e.path().filename().string().starts_with("submap_")) {
      EXPECT_EQ(ReadFile(e.path()), ReadFile(other)) << e.path().filename();
    }
  }
}

}  // namespace
}  // namespace glocal_test
