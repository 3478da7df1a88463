// The frontier service in runs with the simulator, the sliding window and the global map: it
// assembles the window's submaps, computes their candidates and skeletons, follows the submap
// poses and publishes the frontier set; two lockstep runs of the same mission give the same set.
// In a run paced by the wall clock, this test process asks it for paths.

#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <thread>

#include "glocal/transport/convert.h"
#include "glocal/transport/participant.h"
#include "glocal/transport/publisher.h"
#include "glocal/transport/subscriber.h"
#include "glocal/transport/topics.h"
#include "glocal_msgs/frontiersPubSubTypes.h"
#include "glocal_msgs/sensingPubSubTypes.h"
#include "launcher_process.h"

namespace glocal_test {
namespace {

namespace transport = glocal::transport;
namespace msgs = glocal_msgs::frontiers;

// The maze's first 40 s at moderate drift: a partly explored maze, so frontiers must be left.
fs::path WriteMission(const fs::path& dir, const std::string& clock) {
  const fs::path file = dir / "frontiers_maze.yaml";
  std::ofstream(file) << "name: frontiers_maze\n"
                      << "seed: 2\n"
                      << "drift: moderate\n"
                      << "world: " << World("maze") << "\n"
                      << "clock: {step_period_s: 0.1, duration_s: 40.0, " << clock << "}\n"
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
  const fs::path mission = WriteMission(dir.path(), "mode: lockstep");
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

// The run is paced by the wall clock (x2) so that this process can join it. Once the set has
// frontiers and two submaps exist, it asks for the closest reachable frontier from where the
// robot was when the second submap was cut at 12 s (odometry frame; that submap saw it there),
// for a path from a non-finite start and for one from far outside the map, and checks each
// answer.
TEST(FrontiersRun, PathRequestsAreAnsweredWhileTheMazeIsExplored) {
  TempDir dir("frontiers_paths");
  const fs::path mission = WriteMission(dir.path(), "mode: realtime, realtime_factor: 2.0");
  const fs::path out = dir.path() / "run";
  Child launcher =
      Start({Launcher(), "run", mission.string(), "--no-progress", "--out", out.string()},
            dir.path(), "launcher");
  ASSERT_GT(launcher.pid, 0);
  LauncherGuard guard{launcher.pid};
  ASSERT_TRUE(WaitUntil([&] { return fs::exists(out / "logs"); }, 60s));

  auto participant = transport::Participant::Create({.name = "frontiers_path_test"});
  ASSERT_TRUE(participant.ok()) << participant.reason();
  transport::SubscriberOptions<msgs::FrontierSetPubSubType> set_options;
  set_options.endpoint = {.profile = "glocal_state", .depth = 1, .lockstep = false};
  auto sets = transport::Subscriber<msgs::FrontierSetPubSubType>::Create(
      **participant, glocal::topics::kFrontierSet, set_options);
  ASSERT_TRUE(sets.ok()) << sets.reason();
  transport::SubscriberOptions<msgs::GlobalPathResponsePubSubType> response_options;
  response_options.endpoint = {.profile = "glocal_stream_copy", .depth = 16, .lockstep = false};
  auto responses = transport::Subscriber<msgs::GlobalPathResponsePubSubType>::Create(
      **participant, glocal::topics::kGlobalPathResponse, response_options);
  ASSERT_TRUE(responses.ok()) << responses.reason();
  transport::SubscriberOptions<glocal_msgs::sensing::GroundTruthPubSubType> truth_options;
  truth_options.endpoint = {.profile = "glocal_stream", .depth = 64, .lockstep = false};
  truth_options.queue_capacity = 1024;
  auto truth = transport::Subscriber<glocal_msgs::sensing::GroundTruthPubSubType>::Create(
      **participant, glocal::topics::kGroundTruth, truth_options);
  ASSERT_TRUE(truth.ok()) << truth.reason();
  auto requests = transport::Publisher<msgs::GlobalPathRequestPubSubType>::Create(
      **participant, glocal::topics::kGlobalPathRequest,
      {.profile = "glocal_stream_copy", .depth = 16, .lockstep = false});
  ASSERT_TRUE(requests.ok()) << requests.reason();

  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::optional<std::array<double, 3>> at_cut;
  std::map<uint64_t, std::array<double, 3>> starts{{2, {nan, 0.0, 0.0}},
                                                   {3, {1000.0, 1000.0, 0.0}}};
  std::optional<msgs::FrontierSet> asked_with;
  std::map<uint64_t, msgs::GlobalPathResponse> answers;
  while (!Exited(launcher.pid) && (!asked_with || answers.size() < starts.size())) {
    for (const auto& g : (*truth)->TakeAll()) {
      if (at_cut || transport::FromWire(g->header().stamp()).seconds() < 12.0) continue;
      at_cut = {g->T_O_B().x(), g->T_O_B().y(), g->T_O_B().z()};
      starts[1] = *at_cut;
    }
    for (const auto& set : (*sets)->TakeAll()) {
      // Submaps are cut every 6 s: from 13 s on there are two.
      const double t = transport::FromWire(set->header().stamp()).seconds();
      if (asked_with || !at_cut || set->frontiers().empty() || t < 13.0) continue;
      if ((*requests)->matched_readers() == 0) continue;
      asked_with = *set;
      for (const auto& [id, p] : starts) {
        msgs::GlobalPathRequest r;
        r.header().stamp(set->header().stamp());
        r.request_id(id);
        r.start_O().x(p[0]);
        r.start_O().y(p[1]);
        r.start_O().z(p[2]);
        r.to_closest_frontier(true);
        ASSERT_TRUE((*requests)->Write(r).ok());
      }
    }
    for (const auto& r : (*responses)->TakeAll()) answers[r->request_id()] = *r;
    std::this_thread::sleep_for(10ms);
  }
  const auto status = WaitExit(launcher.pid, 60s);
  guard.pid = -1;
  ASSERT_TRUE(status.has_value());
  ASSERT_EQ(ExitCode(*status), 0) << ReadFile(launcher.err);
  ASSERT_TRUE(at_cut.has_value()) << "no ground truth from 12 s on";
  ASSERT_TRUE(asked_with.has_value()) << "no frontier set with frontiers after 13 s";
  ASSERT_EQ(answers.size(), 3u);

  const msgs::GlobalPathResponse& found = answers.at(1);
  EXPECT_EQ(found.status(), msgs::PATH_FOUND) << found.reason();
  EXPECT_TRUE(found.reason().empty());
  EXPECT_LT(found.frontier_id(), asked_with->frontiers().size());
  ASSERT_FALSE(found.waypoints().empty());
  for (const auto& w : found.waypoints()) {
    EXPECT_TRUE(std::isfinite(w.position_M().x()) && std::isfinite(w.position_M().y()) &&
                std::isfinite(w.position_M().z()));
  }
  EXPECT_EQ(answers.at(2).status(), msgs::PATH_REJECTED);
  EXPECT_EQ(answers.at(2).reason(), "the start is not finite");
  EXPECT_TRUE(answers.at(2).waypoints().empty());
  EXPECT_EQ(answers.at(3).status(), msgs::PATH_NO_START);
  EXPECT_FALSE(answers.at(3).reason().empty());

  const nlohmann::json node = ReadJson(out / "components" / "frontiers.json")["node"];
  ASSERT_TRUE(node.is_object());
  EXPECT_EQ(node["paths"]["found"], 1) << node["paths"].dump();
  EXPECT_EQ(node["paths"]["rejected"], 1);
  EXPECT_EQ(node["paths"]["no_start"], 1);
  EXPECT_GT(node["clearance_bytes"].get<int64_t>(), 0);
}

}  // namespace
}  // namespace glocal_test
