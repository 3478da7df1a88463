// The simulator, the route planner and the evaluator end to end through the launcher: a
// complete run folder, early ends (route complete, collision), reproducibility across process
// layouts, and bad worlds that must stop the launcher before anything runs.

#include <fstream>

#include "launcher_process.h"

namespace glocal_test {
namespace {

bool IsPng(const fs::path& file) {
  const std::string bytes = ReadFile(file);
  return bytes.size() > 8 && bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0;
}

// A room mission with extra YAML appended under `components:`.
fs::path RoomMission(const fs::path& dir, const std::string& name, const std::string& world_file,
                     const std::string& components) {
  const fs::path file = dir / (name + ".yaml");
  std::ofstream(file) << "name: " << name << "\n"
                      << "seed: 1\n"
                      << "world: " << world_file << "\n"
                      << "clock: {mode: lockstep, step_period_s: 0.1, duration_s: 60.0}\n"
                      << "processes:\n"
                      << "  - component: sensing\n"
                      << "  - component: planning\n"
                      << "  - component: evaluation\n"
                      << "components:\n"
                      << components;
  return file;
}

Finished RunGlocal(const fs::path& dir, const std::vector<std::string>& args, const fs::path& out) {
  std::vector<std::string> argv{"run"};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.insert(argv.end(), {"--no-progress", "--out", out.string()});
  return RunLauncher(argv, dir, "launcher-" + out.filename().string(), 600s);
}

TEST(SimRun, RoomRouteFlightWritesACompleteRunRecord) {
  TempDir dir("room");
  const fs::path out = dir.path() / "run";
  // The shipped room mission explores; this is the route stand-in's check.
  const auto f =
      RunGlocal(dir.path(), {Mission("room"), "--set", "components.planning.planner=route"}, out);
  ASSERT_EQ(f.exit_code, 0) << f.err;
  const nlohmann::json s = ReadJson(out / "summary.json");
  EXPECT_EQ(s["result"], "ok");
  // The route stand-in finishes its loop and ends the run before the duration.
  EXPECT_EQ(s["end_reason"], "route complete") << s.dump(2);
  EXPECT_EQ(s["ended_by"], "planning");
  EXPECT_LT(s["sim_time_s"].get<double>(), 60.0);
  EXPECT_TRUE(s["finished"].get<bool>());
  EXPECT_FALSE(s["collided"].get<bool>());
  // No drift: the odometry is the truth, exactly.
  EXPECT_EQ(s["position_error_final_m"].get<double>(), 0.0);
  EXPECT_EQ(s["position_error_max_m"].get<double>(), 0.0);
  EXPECT_GT(s["distance_m"].get<double>(), 10.0);
  // A lap of a closed 8 x 6 m room sees most of it.
  EXPECT_GT(s["coverage_reachable_percent"].get<double>(), 70.0);
  EXPECT_GT(s["coverage_percent"].get<double>(), 50.0);
  EXPECT_LE(s["coverage_reachable_percent"].get<double>(), 100.0);
  EXPECT_TRUE(s["t50_s"].is_number());
  EXPECT_EQ(s["trajectory_hash"].get<std::string>().size(), 16u);
  for (const char* c : {"sensing", "planning", "evaluation"}) {
    EXPECT_TRUE(s["cpu_core_fraction"][c].is_number()) << c;
    EXPECT_GT(s["peak_rss_mb"][c].get<double>(), 1.0) << c;
  }
  for (const char* file :
       {"timeseries.csv", "trajectory.csv", "world_topdown.pgm", "world_topdown.json"}) {
    EXPECT_TRUE(fs::exists(out / file)) << file;
  }
  // One row per second of sim time, plus the final one.
  const std::string series = ReadFile(out / "timeseries.csv");
  const auto lines = std::count(series.begin(), series.end(), '\n');
  EXPECT_GE(lines, static_cast<long>(s["sim_time_s"].get<double>()) + 1);
  ASSERT_TRUE(s["plots"].contains("files")) << s["plots"].dump();
  EXPECT_TRUE(IsPng(out / "coverage.png"));
  EXPECT_TRUE(IsPng(out / "map_topdown.png"));
}

// The same mission and seed give the same ground-truth trajectory, bit for bit, whether the
// components run as processes or as threads of one process; another seed gives another one.
TEST(SimRun, SameSeedSameTrajectoryInEveryLayout) {
  TempDir dir("repro");
  const std::vector<std::string> base = {Mission("room"), "--drift", "severe"};
  auto hash = [&](const std::string& tag, std::vector<std::string> extra) {
    std::vector<std::string> args = base;
    args.insert(args.end(), extra.begin(), extra.end());
    const auto f = RunGlocal(dir.path(), args, dir.path() / tag);
    EXPECT_EQ(f.exit_code, 0) << f.err;
    const nlohmann::json s = ReadJson(dir.path() / tag / "summary.json");
    EXPECT_GT(s.value("position_error_max_m", 0.0), 0.0) << "severe drift drifts";
    return s.value("trajectory_hash", std::string("none"));
  };
  const std::string a = hash("processes-1", {"--seed", "3"});
  const std::string b = hash("processes-2", {"--seed", "3"});
  const std::string c = hash("threads", {"--seed", "3", "--single-process"});
  const std::string d = hash("other-seed", {"--seed", "4"});
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, c);
  EXPECT_NE(a, d);
}

TEST(SimRun, FlyingIntoThePillarIsACollisionThatEndsTheRun) {
  TempDir dir("collision");
  // The pillar of the room stands at x in [1, 2]; the route runs straight into it.
  const fs::path mission = RoomMission(dir.path(), "into_pillar", World("room"),
                                       "  planning:\n"
                                       "    route:\n"
                                       "      waypoints:\n"
                                       "        - position: [0.0, 0.0, 0.0]\n"
                                       "        - position: [1.5, 0.0, 0.0]\n");
  const fs::path out = dir.path() / "run";
  const auto f = RunGlocal(dir.path(), {mission.string()}, out);
  ASSERT_EQ(f.exit_code, 0) << f.err;
  const nlohmann::json s = ReadJson(out / "summary.json");
  EXPECT_EQ(s["end_reason"], "collision") << s.dump(2);
  EXPECT_EQ(s["ended_by"], "sensing");
  EXPECT_TRUE(s["collided"].get<bool>());
  EXPECT_EQ(s["collisions"].get<int>(), 1);
  // It touched the pillar's face (x = 1) with its 0.3 m body: it got no further than x = 0.7.
  EXPECT_LT(s["distance_m"].get<double>(), 0.75);
  EXPECT_GT(s["distance_m"].get<double>(), 0.6);
}

TEST(SimRun, FlyingPastTheWallIsNoCollision) {
  TempDir dir("pass");
  // 0.5 m beside the pillar's face (x = 1): body radius 0.3 m, no contact.
  const fs::path mission = RoomMission(dir.path(), "past_pillar", World("room"),
                                       "  planning:\n"
                                       "    route:\n"
                                       "      waypoints:\n"
                                       "        - position: [0.0, 0.0, 0.0]\n"
                                       "        - position: [0.5, 0.0, 0.0]\n"
                                       "        - position: [0.5, 2.0, 0.0]\n"
                                       "        - position: [0.5, -2.0, 0.0]\n");
  const fs::path out = dir.path() / "run";
  const auto f = RunGlocal(dir.path(), {mission.string()}, out);
  ASSERT_EQ(f.exit_code, 0) << f.err;
  const nlohmann::json s = ReadJson(out / "summary.json");
  EXPECT_EQ(s["end_reason"], "route complete") << s.dump(2);
  EXPECT_FALSE(s["collided"].get<bool>());
}

// Bad worlds stop the launcher with exit code 2 and a message naming the problem, and start
// nothing.
void ExpectRejected(const fs::path& dir, const fs::path& mission,
                    const std::vector<std::string>& mentions) {
  const fs::path out = dir / "run";
  const auto f = RunGlocal(dir, {mission.string()}, out);
  EXPECT_EQ(f.exit_code, 2) << f.err;
  ExpectMentions(f.err, mentions);
  EXPECT_FALSE(fs::exists(out / "summary.json")) << "a bad world must start nothing";
}

TEST(SimBadWorld, MissingMesh) {
  TempDir dir("missing_mesh");
  const fs::path world = dir.path() / "world.yaml";
  std::ofstream(world)
      << "world:\n  mesh: no_such_mesh.ply\n  bounds: {min: [-1, -1, -1], max: [1, 1, 1]}\n"
         "  start: {position: [0, 0, 0]}\n";
  ExpectRejected(dir.path(), RoomMission(dir.path(), "m", world.string(), "  planning: {}\n"),
                 {"components.sensing", "no_such_mesh.ply"});
}

TEST(SimBadWorld, UnreadableMesh) {
  TempDir dir("garbage_mesh");
  std::ofstream(dir.path() / "garbage.ply") << "ply\nthis is not a mesh\n";
  const fs::path world = dir.path() / "world.yaml";
  std::ofstream(world)
      << "world:\n  mesh: garbage.ply\n  bounds: {min: [-1, -1, -1], max: [1, 1, 1]}\n"
         "  start: {position: [0, 0, 0]}\n";
  ExpectRejected(dir.path(), RoomMission(dir.path(), "m", world.string(), "  planning: {}\n"),
                 {"garbage.ply"});
}

TEST(SimBadWorld, StartInsideTheRoomsPillar) {
  TempDir dir("start_in_pillar");
  const fs::path world = dir.path() / "world.yaml";
  std::ofstream(world)
      << "world:\n  generator: {type: room}\n  start: {position: [1.5, 0.0, 0.0]}\n";
  ExpectRejected(dir.path(), RoomMission(dir.path(), "m", world.string(), "  planning: {}\n"),
                 {"start"});
}

TEST(SimBadWorld, BoundsThatDoNotContainTheStart) {
  TempDir dir("start_outside");
  const fs::path world = dir.path() / "world.yaml";
  std::ofstream(world) << "world:\n  generator: {type: room}\n"
                          "  bounds: {min: [1, 1, -1], max: [3, 3, 1]}\n";
  ExpectRejected(dir.path(), RoomMission(dir.path(), "m", world.string(), "  planning: {}\n"),
                 {"start", "bounds"});
}

TEST(SimBadWorld, UnknownKeys) {
  TempDir dir("unknown_keys");
  const fs::path world = dir.path() / "world.yaml";
  std::ofstream(world) << "world:\n  generator: {type: room, colour: blue}\n";
  ExpectRejected(
      dir.path(),
      RoomMission(dir.path(), "m", world.string(), "  sensing:\n    lidar: {beems: 16}\n"),
      {"components.sensing.world.generator.colour", "components.sensing.lidar.beems",
       "unknown key"});
}

}  // namespace
}  // namespace glocal_test
