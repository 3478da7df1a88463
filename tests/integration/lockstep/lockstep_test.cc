// The relay chain through the launcher: lockstep results depend only on the seed, never on
// the process layout or the run; a realtime run completes.

#include <string>

#include "launcher_process.h"

namespace glocal_test {
namespace {

struct SinkResult {
  std::string hash;
  int64_t batches_received = -1;
};

// Runs relay_chain with `extra` arguments and returns the sink's result; fails the test if
// the run does not end ok.
SinkResult RunChain(const TempDir& dir, const std::string& name,
                    const std::vector<std::string>& extra) {
  const fs::path run_dir = dir.path() / name;
  std::vector<std::string> args{"run", Mission("relay_chain"), "--no-progress", "--out",
                                run_dir.string()};
  args.insert(args.end(), extra.begin(), extra.end());
  const auto f = RunLauncher(args, dir.path(), name, 600s);
  const nlohmann::json summary = ReadJson(run_dir / "summary.json");
  EXPECT_EQ(f.exit_code, 0) << name << ":\n" << f.err << (summary.is_null() ? "" : summary.dump(2));
  EXPECT_TRUE(summary.is_object()) << name << ": no summary.json";
  if (!summary.is_object()) return {};
  EXPECT_EQ(summary.value("result", ""), "ok") << name << ": " << summary.value("reason", "");
  // The clock's owner saw every member leave, although the launcher's progress display (not a
  // member) still read the clock.
  int owners = 0;
  for (const auto& entry : fs::directory_iterator(run_dir / "components")) {
    if (entry.path().extension() != ".json") continue;
    const nlohmann::json component = ReadJson(entry.path());
    if (!component.is_object() || !component.contains("clock")) continue;
    ++owners;
    EXPECT_EQ(component["clock"].value("members_left", false), true)
        << name << ": " << component["clock"].dump();
    // The step wall-time percentiles are ordered and positive.
    const nlohmann::json& ms = component["clock"]["step_wall_ms"];
    EXPECT_TRUE(ms.is_object()) << component["clock"].dump();
    if (!ms.is_object()) continue;
    EXPECT_GT(ms.value("p50", 0.0), 0.0);
    EXPECT_LE(ms.value("p50", 0.0), ms.value("p90", 0.0));
    EXPECT_LE(ms.value("p90", 0.0), ms.value("p99", 0.0));
    EXPECT_LE(ms.value("p99", 0.0), ms.value("max", 0.0));
  }
  EXPECT_EQ(owners, 1) << name << ": one component owns the clock";
  SinkResult r;
  const nlohmann::json sink = ReadJson(run_dir / "components" / "relay_sink.json");
  EXPECT_TRUE(sink.is_object() && sink["node"].is_object()) << name << ": no relay_sink.json";
  if (!sink.is_object() || !sink["node"].is_object()) return r;
  EXPECT_TRUE(sink["node"]["hash"].is_string()) << sink.dump(2);
  EXPECT_TRUE(sink["node"]["batches_received"].is_number_integer()) << sink.dump(2);
  if (sink["node"]["hash"].is_string()) r.hash = sink["node"]["hash"].get<std::string>();
  if (sink["node"]["batches_received"].is_number_integer()) {
    r.batches_received = sink["node"]["batches_received"].get<int64_t>();
  }
  return r;
}

TEST(Lockstep, SameHashInProcessesAndInOneProcess) {
  TempDir dir("layout");
  std::vector<std::string> hashes;
  for (const std::string seed : {"11", "12"}) {
    SCOPED_TRACE("seed " + seed);
    const SinkResult multi = RunChain(dir, "multi-seed" + seed, {"--seed", seed});
    const SinkResult single =
        RunChain(dir, "single-seed" + seed, {"--seed", seed, "--single-process"});
    ASSERT_FALSE(multi.hash.empty());
    EXPECT_EQ(multi.hash, single.hash) << "the process layout changed the result";
    EXPECT_EQ(multi.batches_received, single.batches_received);
    EXPECT_GT(multi.batches_received, 0);
    hashes.push_back(multi.hash);
  }
  ASSERT_EQ(hashes.size(), 2u);
  EXPECT_NE(hashes[0], hashes[1]) << "different seeds gave the same sink hash";
}

TEST(Lockstep, SameSeedTwiceGivesTheSameHash) {
  TempDir dir("repeat");
  const SinkResult first = RunChain(dir, "first", {"--seed", "7"});
  const SinkResult second = RunChain(dir, "second", {"--seed", "7"});
  ASSERT_FALSE(first.hash.empty());
  EXPECT_EQ(first.hash, second.hash);
  EXPECT_EQ(first.batches_received, second.batches_received);
}

TEST(Lockstep, RealtimeRunCompletes) {
  TempDir dir("realtime");
  const fs::path run_dir = dir.path() / "run";
  const auto f = RunLauncher({"run", Mission("relay_chain"), "--realtime=20", "--set",
                              "clock.duration_s=2", "--no-progress", "--out", run_dir.string()},
                             dir.path(), "realtime", 300s);
  const nlohmann::json summary = ReadJson(run_dir / "summary.json");
  ASSERT_EQ(f.exit_code, 0) << f.err;
  ASSERT_TRUE(summary.is_object());
  EXPECT_EQ(summary.value("result", ""), "ok") << summary.value("reason", "");
  EXPECT_EQ(summary.value("clock_mode", ""), "realtime");
}

}  // namespace
}  // namespace glocal_test
