// The launcher as a user drives it: crashes and restarts of components, Ctrl-C, bad configs,
// experiments and the compose file. Every test starts `glocal` as a child process on the DDS
// domain ctest gives it and writes into a fresh folder.

#include <yaml-cpp/yaml.h>

#include <map>

#include "launcher_process.h"

namespace glocal_test {
namespace {

const std::vector<std::string> kComponents = {"relay_source", "relay_stage", "relay_sink"};

// Starts relay_chain in realtime mode and waits until every component runs and the clock has
// started ticking (the clock owner logs the end of the start-up handshake).
struct RunningChain {
  Child launcher;
  LauncherGuard guard;
  fs::path run_dir;
  std::map<std::string, pid_t> pids;  // component -> pid
};

void StartChain(const fs::path& dir, const std::vector<std::string>& sets, RunningChain& chain) {
  chain.run_dir = dir / "run";
  std::vector<std::string> argv{Launcher(), "run", Mission("relay_chain")};
  for (const auto& s : sets) argv.insert(argv.end(), {"--set", s});
  argv.insert(argv.end(), {"--no-progress", "--out", chain.run_dir.string()});
  chain.launcher = Start(argv, dir, "launcher");
  chain.guard.pid = chain.launcher.pid;
  ASSERT_GT(chain.launcher.pid, 0);
  const pid_t launcher = chain.launcher.pid;
  const bool ready = WaitUntil(
      [&] {
        if (Exited(launcher)) return true;  // ended early: fail below
        for (const auto& c : kComponents) {
          if (!ChildNamed(launcher, "glocal_" + c)) return false;
        }
        return FileContains(chain.run_dir / "logs" / "relay_source.log", "members ready");
      },
      180s);
  ASSERT_TRUE(ready) << "the chain did not start within 180 s; launcher stderr:\n"
                     << ReadFile(chain.launcher.err);
  for (const auto& c : kComponents) {
    const auto pid = ChildNamed(launcher, "glocal_" + c);
    ASSERT_TRUE(pid) << "glocal_" << c << " is not running; launcher stderr:\n"
                     << ReadFile(chain.launcher.err);
    chain.pids[c] = *pid;
  }
  // Let it step for a while (realtime: ~10 ticks per second).
  std::this_thread::sleep_for(1s);
}

std::vector<pid_t> RunPids(const RunningChain& chain) {
  std::vector<pid_t> pids{chain.launcher.pid};
  for (const auto& [c, pid] : chain.pids) pids.push_back(pid);
  return pids;
}

const nlohmann::json* ProcessOf(const nlohmann::json& summary, const std::string& component) {
  if (!summary.contains("processes")) return nullptr;
  for (const auto& p : summary["processes"]) {
    if (p.value("component", "") == component) return &p;
  }
  return nullptr;
}

// Exit code, then the summary.
int FinishChain(RunningChain& chain, nlohmann::json& summary) {
  const auto status = WaitExit(chain.launcher.pid, 240s);
  if (!status) {
    ADD_FAILURE() << "launcher did not exit within 240 s";
    return -1;
  }
  chain.guard.pid = -1;
  summary = ReadJson(chain.run_dir / "summary.json");
  return ExitCode(*status);
}

std::string Diagnostics(const RunningChain& chain, const nlohmann::json& summary) {
  std::string s = "launcher stderr:\n" + ReadFile(chain.launcher.err) + "\nsummary.json:\n" +
                  (summary.is_null() ? std::string("(none)") : summary.dump(2));
  for (const auto& c : kComponents)
    s += "\n--- " + c + ".log\n" + ReadFile(chain.run_dir / "logs" / (c + ".log"));
  return s;
}

TEST(LauncherCrash, SigkilledStageEndsTheRunAndLeavesNoShm) {
  TempDir dir("sigkill");
  const auto before = ShmNames();
  RunningChain chain;
  ASSERT_NO_FATAL_FAILURE(StartChain(
      dir.path(), {"clock.mode=realtime", "clock.duration_s=120", "processes[1].on_exit=end_run"},
      chain));
  ASSERT_EQ(kill(chain.pids["relay_stage"], SIGKILL), 0);

  nlohmann::json summary;
  const int code = FinishChain(chain, summary);
  const std::string why = Diagnostics(chain, summary);
  EXPECT_EQ(code, 1) << why;
  ASSERT_TRUE(summary.is_object()) << why;
  EXPECT_EQ(summary.value("result", ""), "failed") << why;
  const std::string reason = summary.value("reason", "");
  EXPECT_NE(reason.find("relay_stage"), std::string::npos) << reason;
  EXPECT_NE(reason.find("killed by signal 9"), std::string::npos) << reason;
  const auto left = ShmLeftovers(before, RunPids(chain));
  EXPECT_TRUE(left.empty()) << "left in /dev/shm:\n  " << Join(left);
}

TEST(LauncherCrash, SigkilledStageIsRestartedAndTheRunSucceeds) {
  TempDir dir("restart");
  const auto before = ShmNames();
  RunningChain chain;
  ASSERT_NO_FATAL_FAILURE(
      StartChain(dir.path(), {"clock.mode=realtime", "clock.duration_s=6"}, chain));
  const pid_t stage = chain.pids["relay_stage"];
  ASSERT_EQ(kill(stage, SIGKILL), 0);
  // The launcher must start a new relay_stage (its pid differs from the killed one).
  const bool restarted = WaitUntil(
      [&] {
        const auto pid = ChildNamed(chain.launcher.pid, "glocal_relay_stage");
        return (pid && *pid != stage) || Exited(chain.launcher.pid);
      },
      60s, 20ms);
  EXPECT_TRUE(restarted);
  std::vector<pid_t> pids = RunPids(chain);
  if (const auto pid = ChildNamed(chain.launcher.pid, "glocal_relay_stage")) pids.push_back(*pid);

  nlohmann::json summary;
  const int code = FinishChain(chain, summary);
  const std::string why = Diagnostics(chain, summary);
  ASSERT_TRUE(summary.is_object()) << why;
  const nlohmann::json* p = ProcessOf(summary, "relay_stage");
  ASSERT_NE(p, nullptr) << why;
  EXPECT_EQ(p->value("restarts", -1), 1) << why;
  ASSERT_TRUE((*p)["exits"].is_array() && !(*p)["exits"].empty()) << why;
  EXPECT_NE((*p)["exits"][0].value("status", "").find("signal 9"), std::string::npos) << why;
  EXPECT_EQ(summary.value("result", ""), "ok") << why;
  EXPECT_EQ(code, 0) << why;
  const auto left = ShmLeftovers(before, pids);
  EXPECT_TRUE(left.empty()) << "left in /dev/shm:\n  " << Join(left);
}

TEST(LauncherInterrupt, SigintStopsEveryComponentAndLeavesNoShm) {
  TempDir dir("sigint");
  const auto before = ShmNames();
  RunningChain chain;
  ASSERT_NO_FATAL_FAILURE(
      StartChain(dir.path(), {"clock.mode=realtime", "clock.duration_s=120"}, chain));
  ASSERT_EQ(kill(chain.launcher.pid, SIGINT), 0);

  nlohmann::json summary;
  const int code = FinishChain(chain, summary);
  const std::string why = Diagnostics(chain, summary);
  EXPECT_EQ(code, 130) << why;
  ASSERT_TRUE(summary.is_object()) << why;
  EXPECT_EQ(summary.value("result", ""), "interrupted") << why;
  for (const auto& [component, pid] : chain.pids) {
    // Reaped by the launcher, so the pid is gone (or reused by an unrelated process).
    EXPECT_EQ(Cmdline(pid).find(chain.run_dir.string()), std::string::npos)
        << component << " still runs";
  }
  const auto left_processes = ProcessesMatching({"glocal_relay_", chain.run_dir.string()});
  EXPECT_TRUE(left_processes.empty())
      << left_processes.size() << " glocal_relay_* processes of the run left";
  const auto left = ShmLeftovers(before, RunPids(chain));
  EXPECT_TRUE(left.empty()) << "left in /dev/shm:\n  " << Join(left);
}

// ----------------------------------------------------------------------------------------

TEST(LauncherBadConfig, ListsEveryErrorWithItsKeyPath) {
  TempDir dir("badconfig");
  const fs::path mission = dir.path() / "bad.yaml";
  std::ofstream(mission) << "name: bad\n"
                            "seed: 1\n"
                            "clock:\n"
                            "  mode: lockstep\n"
                            "  step_period_s: 0.1\n"
                            "  duration_s: -10.0\n"  // invalid value
                            "  durration_s: 3\n"     // unknown key
                            "processes:\n"
                            "  - component: relay_source\n"
                            "  - component: relay_stage\n"
                            "  - component: relay_sink\n"
                            "components:\n"
                            "  relay_source:\n"
                            "    blocks_per_step: many\n"  // wrong type
                            "  relay_stage:\n"
                            "    gain: 0.5\n";
  const auto f = RunLauncher(
      {"run", mission.string(), "--no-progress", "--out", (dir.path() / "run").string()},
      dir.path(), "launcher", 120s);
  EXPECT_EQ(f.exit_code, 2) << f.err;
  ExpectMentions(f.err, {"clock.durration_s", "unknown key", "clock.duration_s",
                         "components.relay_source.blocks_per_step", "many"});
  EXPECT_FALSE(fs::exists(dir.path() / "run" / "summary.json"))
      << "a bad config must start nothing";
}

TEST(LauncherBadConfig, InvalidOverrideNamesTheKey) {
  TempDir dir("badset");
  const auto f = RunLauncher({"run", Mission("relay_chain"), "--set", "clock.step_period_s=-1",
                              "--no-progress", "--out", (dir.path() / "run").string()},
                             dir.path(), "launcher", 120s);
  EXPECT_EQ(f.exit_code, 2) << f.err;
  ExpectMentions(f.err, {"clock.step_period_s", "-1"});
}

TEST(LauncherBadConfig, UnknownComponentIsNamed) {
  TempDir dir("badcomponent");
  std::string text = ReadFile(Mission("relay_chain"));
  const std::string from = "component: relay_sink";
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, from.size(), "component: relay_sunk");
  const fs::path mission = dir.path() / "unknown_component.yaml";
  std::ofstream(mission) << text;
  const auto f = RunLauncher(
      {"run", mission.string(), "--no-progress", "--out", (dir.path() / "run").string()},
      dir.path(), "launcher", 120s);
  EXPECT_EQ(f.exit_code, 2) << f.err;
  ExpectMentions(f.err, {"relay_sunk"});
}

// ----------------------------------------------------------------------------------------

// RFC 4180 rows (quoted fields may hold commas, quotes and newlines).
std::vector<std::vector<std::string>> ParseCsv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string field;
  bool quoted = false;
  bool any = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
      any = true;
    } else if (c == ',') {
      row.push_back(field);
      field.clear();
      any = true;
    } else if (c == '\n') {
      row.push_back(field);
      rows.push_back(row);
      row.clear();
      field.clear();
      any = false;
    } else {
      field += c;
      any = true;
    }
  }
  if (any) {
    row.push_back(field);
    rows.push_back(row);
  }
  return rows;
}

TEST(LauncherExperiment, ThreeSeedsRunInParallelAndDiffer) {
  TempDir dir("experiment");
  const fs::path out = dir.path() / "exp";
  const auto f =
      RunLauncher({"experiment", (SourceDir() / "config/experiments/relay_seeds.yaml").string(),
                   "--out", out.string(), "--jobs", "2"},
                  dir.path(), "launcher", 900s);
  ASSERT_EQ(f.exit_code, 0) << f.err;
  const nlohmann::json experiment = ReadJson(out / "experiment.json");
  ASSERT_TRUE(experiment.is_object()) << f.err;
  ASSERT_TRUE(experiment["groups"].is_object());
  ASSERT_EQ(experiment["groups"].size(), 1u) << experiment["groups"].dump(2);
  const auto& group = experiment["groups"].begin().value();
  EXPECT_EQ(group.value("runs", 0), 3) << group.dump(2);
  EXPECT_EQ(group.value("ok", 0), 3) << group.dump(2);

  std::set<std::string> hashes;
  ASSERT_EQ(experiment["runs"].size(), 3u);
  for (const auto& run : experiment["runs"]) {
    EXPECT_EQ(run.value("result", ""), "ok") << run.dump(2);
    const auto& node = run["summary"]["components"]["relay_sink"]["node"];
    ASSERT_TRUE(node.is_object() && node["hash"].is_string()) << run.dump(2);
    hashes.insert(node["hash"].get<std::string>());
  }
  EXPECT_EQ(hashes.size(), 3u) << "the three seeds must give three different sink hashes";

  // The metric table aggregates a top-level and a nested (dotted) summary value over the runs.
  const nlohmann::json table = ReadJson(out / "table.json");
  ASSERT_TRUE(table.is_object() && table.size() == 1u) << table.dump(2);
  const auto& row = table.begin().value();
  EXPECT_EQ(row["sim_s"].value("n", 0), 3) << row.dump(2);
  EXPECT_NEAR(row["sim_s"].value("mean", 0.0), 5.0, 0.2) << row.dump(2);
  EXPECT_EQ(row["cpu_core_fraction.relay_sink"].value("n", 0), 3) << row.dump(2);
  EXPECT_GT(row["cpu_core_fraction.relay_sink"].value("mean", 0.0), 0.0) << row.dump(2);

  const auto rows = ParseCsv(ReadFile(out / "runs.csv"));
  ASSERT_EQ(rows.size(), 4u) << "runs.csv: a header and one row per run";
  const auto& header = rows[0];
  const auto column =
      std::find(header.begin(), header.end(), "summary.components.relay_sink.node.hash");
  ASSERT_NE(column, header.end()) << "runs.csv has no sink hash column";
  const auto index = static_cast<size_t>(column - header.begin());
  std::set<std::string> csv_hashes;
  for (size_t r = 1; r < rows.size(); ++r) {
    ASSERT_EQ(rows[r].size(), header.size()) << "row " << r << " has a different number of fields";
    csv_hashes.insert(rows[r][index]);
  }
  EXPECT_EQ(csv_hashes, hashes);

  // --resume keeps the runs that finished and runs again the one whose summary is gone (a run
  // cut short): the kept summaries are the same files, the new one gives the same hash.
  const std::string cut = experiment["runs"][0]["id"].get<std::string>();
  ASSERT_TRUE(fs::remove(out / "runs" / cut / "summary.json"));
  const auto g =
      RunLauncher({"experiment", (SourceDir() / "config/experiments/relay_seeds.yaml").string(),
                   "--out", out.string(), "--jobs", "2", "--resume"},
                  dir.path(), "resume", 900s);
  ASSERT_EQ(g.exit_code, 0) << g.err;
  const nlohmann::json resumed = ReadJson(out / "experiment.json");
  ASSERT_TRUE(resumed.is_object() && resumed["runs"].size() == 3u) << g.err;
  for (size_t i = 0; i < 3; ++i) {
    const auto& before = experiment["runs"][i];
    const auto& after = resumed["runs"][i];
    EXPECT_EQ(after.value("result", ""), "ok") << after.dump(2);
    EXPECT_EQ(after["summary"]["components"]["relay_sink"]["node"]["hash"],
              before["summary"]["components"]["relay_sink"]["node"]["hash"]);
    if (i == 0) {
      EXPECT_NE(after["summary"].value("wall_s", 0.0), before["summary"].value("wall_s", 0.0))
          << "the cut run was not run again";
    } else {
      EXPECT_EQ(after["summary"], before["summary"]) << "a finished run was run again";
    }
  }
}

// Ctrl-C during an experiment: the run in progress is stopped, the others are not started, and
// the report still lists every run in its group, the stopped one as interrupted.
TEST(LauncherExperiment, AnInterruptedExperimentReportsEveryRun) {
  TempDir dir("experiment_sigint");
  const fs::path out = dir.path() / "exp";
  LauncherGuard guard;
  const Child launcher = Start(
      {Launcher(), "experiment", (SourceDir() / "config/experiments/relay_seeds.yaml").string(),
       "--out", out.string(), "--jobs", "1"},
      dir.path(), "launcher");
  ASSERT_GT(launcher.pid, 0);
  guard.pid = launcher.pid;
  ASSERT_TRUE(WaitUntil([&] { return ChildNamed(launcher.pid, "glocal").has_value(); }, 60s, 20ms))
      << ReadFile(launcher.err);
  ASSERT_EQ(kill(launcher.pid, SIGINT), 0);
  const auto status = WaitExit(launcher.pid, 120s);
  ASSERT_TRUE(status.has_value()) << "the experiment did not stop";
  guard.pid = -1;
  const std::string err = ReadFile(launcher.err);
  EXPECT_EQ(ExitCode(*status), 130) << err;
  const nlohmann::json experiment = ReadJson(out / "experiment.json");
  ASSERT_TRUE(experiment.is_object()) << err;
  EXPECT_EQ(experiment.value("interrupted", false), true);
  ASSERT_EQ(experiment["runs"].size(), 3u) << experiment.dump(2);
  int not_run = 0;
  for (const auto& run : experiment["runs"]) {
    EXPECT_EQ(run.value("mission", ""), "relay_chain") << run.dump(2);
    not_run += run.value("result", "") == "not run";
  }
  EXPECT_GE(not_run, 1) << experiment.dump(2);
  ASSERT_EQ(experiment["groups"].size(), 1u) << experiment["groups"].dump(2);
  EXPECT_EQ(experiment["groups"].begin().value().value("runs", 0), 3);
}

// ----------------------------------------------------------------------------------------

std::vector<std::string> Split(const std::string& line) {
  std::istringstream s(line);
  std::vector<std::string> words;
  std::string w;
  while (s >> w) words.push_back(w);
  return words;
}

// "line N: generated '...' vs committed '...'".
std::string FirstDifference(const std::string& generated, const std::string& committed) {
  std::istringstream a(generated);
  std::istringstream b(committed);
  std::string la;
  std::string lb;
  for (int line = 1;; ++line) {
    const bool more_a = static_cast<bool>(std::getline(a, la));
    const bool more_b = static_cast<bool>(std::getline(b, lb));
    if (!more_a && !more_b) return "same lines (a difference in line endings?)";
    if (!more_a || !more_b || la != lb) {
      return "line " + std::to_string(line) + ": generated '" + (more_a ? la : "<end>") +
             "' vs committed '" + (more_b ? lb : "<end>") + "'";
    }
  }
}

TEST(LauncherCompose, MatchesTheCommittedFileAndTheLaunchersCommands) {
  TempDir dir("compose");
  const auto generated =
      RunLauncher({"compose", "config/missions/maze.yaml"}, dir.path(), "compose", 120s);
  ASSERT_EQ(generated.exit_code, 0) << generated.err;
  const fs::path committed_file = SourceDir() / "docker" / "compose.yaml";
  const std::string committed = ReadFile(committed_file);
  EXPECT_TRUE(generated.out == committed)
      << "docker/compose.yaml is not what `glocal compose config/missions/maze.yaml` prints "
         "(`make compose` regenerates it); "
      << FirstDifference(generated.out, committed);

  if (!fs::exists("/usr/bin/docker-compose")) {
    GTEST_SKIP() << "/usr/bin/docker-compose is missing";
  }
  const auto validated = [&] {
    Child c = Start({"/usr/bin/docker-compose", "-f", committed_file.string(), "config"},
                    dir.path(), "docker-compose");
    const auto status = WaitExit(c.pid, 120s);
    if (!status) StopLauncher(c.pid);
    return std::make_pair(status ? ExitCode(*status) : -1, ReadFile(c.err));
  }();
  EXPECT_EQ(validated.first, 0) << validated.second;

  // The launcher's own commands, from a dry run.
  const std::string x = (dir.path() / "X").string();
  const auto dry =
      RunLauncher({"run", Mission("maze"), "--dry-run", "--out", x}, dir.path(), "dry_run", 120s);
  ASSERT_EQ(dry.exit_code, 0) << dry.err;
  std::vector<std::vector<std::string>> launcher_commands;
  std::istringstream lines(dry.out);
  for (std::string line; std::getline(lines, line);) {
    if (!line.empty()) launcher_commands.push_back(Split(line));
  }
  ASSERT_EQ(launcher_commands.size(), 6u) << dry.out;
  const std::string image_mission =
      "${GLOCAL_MISSION:-/opt/glocal/share/glocal/config/missions/maze.yaml}";

  for (const auto& [label, text] : {std::pair<std::string, std::string>{"generated", generated.out},
                                    std::pair<std::string, std::string>{"committed", committed}}) {
    SCOPED_TRACE(label + " compose file");
    YAML::Node compose;
    ASSERT_NO_THROW(compose = YAML::Load(text));
    ASSERT_TRUE(compose["services"].IsMap());
    std::vector<std::string> services;
    std::vector<std::vector<std::string>> commands;
    for (const auto& service : compose["services"]) {
      services.push_back(service.first.as<std::string>());
      commands.push_back(service.second["command"].as<std::vector<std::string>>());
    }
    ASSERT_EQ(services, (std::vector<std::string>{"sensing", "sliding_window", "submaps",
                                                  "frontiers", "planning", "evaluation"}));
    for (size_t i = 0; i < commands.size(); ++i) {
      std::vector<std::string> expected = launcher_commands[i];
      ASSERT_FALSE(expected.empty());
      expected[0] = fs::path(expected[0]).filename().string();
      for (auto& word : expected) {
        if (word == x + "/config.yaml")
          word = image_mission;
        else if (word == x)
          word = "/run/glocal";
      }
      EXPECT_EQ(commands[i], expected) << "service " << services[i];
    }
  }
}

}  // namespace
}  // namespace glocal_test
