// The submaps process in lockstep runs with the simulator and the sliding window: it collects the
// window's submaps, keeps them in its pose graph, persists them, and after a SIGKILL mid-flight
// the launcher restarts it and it resumes from what it persisted: the run ends with the same
// submaps and the same poses, bit for bit, as an uninterrupted run. The frontier service, killed
// the same way, restores the persisted submaps and ends with the same frontier set.

#include <fstream>
#include <thread>

#include "launcher_process.h"

namespace glocal_test {
namespace {

// The maze's first 60 s at moderate drift (the poses then have something to correct), with
// `restarted` restarted when it dies.
fs::path WriteMission(const fs::path& dir, const std::string& restarted) {
  const fs::path file = dir / (restarted + "_restart.yaml");
  const auto process = [&restarted](const std::string& component) {
    return "  - component: " + component + "\n" +
           (component == restarted ? "    on_exit: restart\n" : "");
  };
  std::ofstream(file) << "name: " << restarted << "_restart\n"
                      << "seed: 3\n"
                      << "drift: moderate\n"
                      << "world: " << World("maze") << "\n"
                      << "clock: {mode: lockstep, step_period_s: 0.1, duration_s: 60.0}\n"
                      << "processes:\n"
                      << process("sensing") << process("sliding_window") << process("submaps")
                      << (restarted == "frontiers" ? process("frontiers") : "")
                      << process("planning") << "components:\n"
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

// Runs the mission into dir/plain, uninterrupted.
void RunPlain(const fs::path& mission, const fs::path& dir) {
  const Finished f = RunLauncher(
      {"run", mission.string(), "--no-progress", "--out", (dir / "plain").string()}, dir, "plain");
  ASSERT_EQ(f.exit_code, 0) << f.err;
}

// Runs the mission into dir/killed, SIGKILLs glocal_<component> once 3 submaps are persisted,
// and waits for the run (the launcher restarting the process) to succeed.
void RunKilledOnce(const fs::path& mission, const fs::path& dir, const std::string& component) {
  const fs::path killed = dir / "killed";
  Child launcher =
      Start({Launcher(), "run", mission.string(), "--no-progress", "--out", killed.string()}, dir,
            "killed");
  LauncherGuard guard{launcher.pid};
  ASSERT_TRUE(
      WaitUntil([&] { return SubmapFiles(killed / "submaps") >= 3; }, std::chrono::minutes(5)))
      << "no submaps persisted";
  std::vector<pid_t> pids = ProcessesMatching({"glocal_" + component, killed.string()});
  ASSERT_EQ(pids.size(), 1u);
  ASSERT_EQ(kill(pids[0], SIGKILL), 0);
  const std::optional<int> status = WaitExit(launcher.pid, std::chrono::minutes(10));
  ASSERT_TRUE(status.has_value()) << "the killed run did not end";
  guard.pid = -1;
  ASSERT_EQ(ExitCode(*status), 0) << ReadFile(launcher.err);
}

TEST(SubmapsRun, RestartAfterSigkillResumesWithTheSameSubmapsAndPoses) {
  TempDir dir("submaps_restart");
  const fs::path mission = WriteMission(dir.path(), "submaps");

  const fs::path plain = dir.path() / "plain";
  ASSERT_NO_FATAL_FAILURE(RunPlain(mission, dir.path()));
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
  ASSERT_NO_FATAL_FAILURE(RunKilledOnce(mission, dir.path(), "submaps"));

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

TEST(FrontiersRun, RestartAfterSigkillRestoresThePersistedSubmapsAndEndsWithTheSameSet) {
  TempDir dir("frontiers_restart");
  const fs::path mission = WriteMission(dir.path(), "frontiers");

  const fs::path plain = dir.path() / "plain";
  ASSERT_NO_FATAL_FAILURE(RunPlain(mission, dir.path()));
  const nlohmann::json a = ReadJson(plain / "components" / "frontiers.json")["node"];
  ASSERT_TRUE(a.is_object());
  EXPECT_EQ(a["submaps"].get<int>(), 9) << a.dump(2);
  EXPECT_EQ(a["restored_submaps"].get<int>(), 0);
  EXPECT_GT(a["last_set"]["clusters"].get<int>(), 0) << a.dump(2);

  // The same run, with the frontier service killed once a few submaps are persisted: the ones
  // finished while it is down reach it only from the run folder.
  const fs::path killed = dir.path() / "killed";
  ASSERT_NO_FATAL_FAILURE(RunKilledOnce(mission, dir.path(), "frontiers"));

  const nlohmann::json b = ReadJson(killed / "components" / "frontiers.json")["node"];
  ASSERT_TRUE(b.is_object());
  EXPECT_GE(b["restored_submaps"].get<int>(), 3) << b.dump(2);
  EXPECT_EQ(b["submaps"], a["submaps"]);
  EXPECT_EQ(b["last_set"], a["last_set"]);
  EXPECT_EQ(b["frontiers_hash"], a["frontiers_hash"]) << "the frontier set after recovery differs";
}

}  // namespace
}  // namespace glocal_test
