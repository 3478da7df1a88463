// The sliding window process in a lockstep run with the simulator, and this test process as a
// late-joining consumer that mirrors the published window over zero-copy data-sharing.

#include <fstream>
#include <sstream>

#include "glocal/voxel/wire/map_mirror.h"
#include "glocal/transport/participant.h"
#include "glocal/transport/subscriber.h"
#include "glocal/transport/topics.h"
#include "glocal_msgs/mappingPubSubTypes.h"
#include "launcher_process.h"

namespace glocal_test {
namespace {

using glocal::voxel::wire::MapMirror;
namespace transport = glocal::transport;
using TsdfType = glocal_msgs::mapping::TsdfBlockBatchPubSubType;
using EsdfType = glocal_msgs::mapping::EsdfBlockBatchPubSubType;

fs::path WriteMission(const fs::path& dir, const std::string& name, const std::string& clock,
                      const std::string& planning) {
  const fs::path file = dir / (name + ".yaml");
  std::ofstream(file) << "name: " << name << "\n"
                      << "seed: 1\n"
                      << "drift: none\n"
                      << "world: " << World("room") << "\n"
                      << "clock: {step_period_s: 0.1, " << clock << "}\n"
                      << "processes:\n"
                      << "  - component: sensing\n"
                      << "  - component: sliding_window\n"
                      << "  - component: planning\n"
                      << "components:\n"
                      << "  planning:\n"
                      << planning;
  return file;
}

// Whether `address` lies in a mapping of a Fast DDS data-sharing pool (a file another process
// created in /dev/shm), i.e. the sample was read in place, not copied.
bool InDataSharingPool(const void* address) {
  std::ifstream maps("/proc/self/maps");
  const auto a = reinterpret_cast<uintptr_t>(address);
  std::string line;
  while (std::getline(maps, line)) {
    std::istringstream in(line);
    std::string range, perms, offset, dev, inode, path;
    in >> range >> perms >> offset >> dev >> inode >> path;
    const size_t dash = range.find('-');
    const uintptr_t lo = std::stoull(range.substr(0, dash), nullptr, 16);
    const uintptr_t hi = std::stoull(range.substr(dash + 1), nullptr, 16);
    if (a >= lo && a < hi) return path.find("fast_datasharing") != std::string::npos;
  }
  return false;
}

// The robot flies 1.5 m and then hovers for longer than the window (10 s): with no drift and no
// range noise every later scan is the same, so the window ends constant and the mirror must
// equal the window's final state exactly. The run is paced by the wall clock (x2), so the mirror
// reliably joins while it is going, however loaded the machine.
TEST(WindowRun, ALateJoiningMirrorEqualsTheWindowByZeroCopy) {
  TempDir dir("window_mirror");
  const fs::path mission = WriteMission(dir.path(), "window_mirror",
                                        "mode: realtime, realtime_factor: 2.0, duration_s: 40.0",
                                        "    planner: route\n"
                                        "    end_run_when_done: false\n"
                                        "    route:\n"
                                        "      waypoints:\n"
                                        "        - position: [0.0, 0.0, 0.0]\n"
                                        "        - position: [-1.5, 0.0, 0.0]\n");
  const fs::path out = dir.path() / "run";
  Child launcher =
      Start({Launcher(), "run", mission.string(), "--no-progress", "--out", out.string()},
            dir.path(), "launcher");
  ASSERT_GT(launcher.pid, 0);
  LauncherGuard guard{launcher.pid};

  // Join late: a few seconds into the run (of 20 s of wall time).
  ASSERT_TRUE(WaitUntil([&] { return fs::exists(out / "logs"); }, 60s));
  std::this_thread::sleep_for(3s);

  auto participant = transport::Participant::Create({.name = "window_mirror_test"});
  ASSERT_TRUE(participant.ok()) << participant.reason();
  const transport::EndpointOptions reader{
      .profile = "glocal_stream", .depth = 2, .max_instances = 1, .lockstep = false};
  auto tsdf = transport::LoanSubscriber<TsdfType>::Create(**participant,
                                                          glocal::topics::kWindowTsdf, reader, 4);
  ASSERT_TRUE(tsdf.ok()) << tsdf.reason();
  auto esdf = transport::LoanSubscriber<EsdfType>::Create(**participant,
                                                          glocal::topics::kWindowEsdf, reader, 4);
  ASSERT_TRUE(esdf.ok()) << esdf.reason();

  MapMirror mirror(glocal::voxel::LayerConfig{}, 0);
  size_t samples = 0, in_pool = 0, overwritten = 0;
  auto drain = [&](auto& subscriber) {
    for (auto& sample : subscriber->TakeAll()) {
      ++samples;
      in_pool += InDataSharingPool(&*sample);
      // Copy out first, then check the writer did not reuse the slot meanwhile.
      const auto status = mirror.Apply(*sample);
      EXPECT_TRUE(status.ok()) << status.reason();
      if (!sample.valid()) ++overwritten;
    }
  };
  while (!Exited(launcher.pid)) {
    drain(*tsdf);
    drain(*esdf);
    std::this_thread::sleep_for(5ms);
  }
  std::this_thread::sleep_for(200ms);
  drain(*tsdf);
  drain(*esdf);
  const auto status = WaitExit(launcher.pid, 10s);
  guard.pid = -1;
  ASSERT_TRUE(status.has_value());
  ASSERT_EQ(ExitCode(*status), 0) << ReadFile(launcher.err);

  const nlohmann::json window = ReadJson(out / "components" / "sliding_window.json");
  ASSERT_TRUE(window.is_object()) << ReadFile(launcher.err);
  const nlohmann::json& s = window["node"];
  ASSERT_TRUE(s.contains("final_tsdf_hash")) << window.dump(2);

  EXPECT_EQ(overwritten, 0u);
  EXPECT_GT(samples, 4u);
  EXPECT_EQ(in_pool, samples) << "every sample must be read in place from the writer's pool";
  EXPECT_GE(s["tsdf_stream"]["snapshots"].get<int>(), 1) << s.dump(2);
  EXPECT_TRUE(mirror.synchronized());
  EXPECT_EQ(mirror.tsdf_stats().gaps, 0u);
  EXPECT_EQ(mirror.esdf_stats().gaps, 0u);
  EXPECT_GT(mirror.tsdf().num_blocks(), 10u);
  EXPECT_EQ(mirror.tsdf().num_blocks(), s["window_blocks"].get<size_t>());
  EXPECT_EQ(glocal::voxel::wire::WireHash(mirror.tsdf()), s["final_tsdf_hash"].get<uint64_t>());
  EXPECT_EQ(glocal::voxel::wire::WireHash(mirror.esdf()), s["final_esdf_hash"].get<uint64_t>());
  EXPECT_TRUE(fs::exists(out / "maps" / "window_mesh.ply"));
  EXPECT_TRUE(fs::exists(out / "maps" / "window_tsdf.pcd"));
}

// The whole room route: the window keeps at most 10 s of scans, its blocks stay bounded, and a
// submap is cut every 6 s of sim time.
TEST(WindowRun, RoomRouteFlightKeepsTheWindowBoundedAndCutsSubmaps) {
  TempDir dir("window_route");
  const fs::path mission =
      WriteMission(dir.path(), "window_route", "mode: lockstep, duration_s: 40.0",
                   "    planner: route\n"
                   "    end_run_when_done: false\n");
  const fs::path out = dir.path() / "run";
  const Finished f = RunLauncher({"run", mission.string(), "--no-progress", "--out", out.string()},
                                 dir.path(), "launcher");
  ASSERT_EQ(f.exit_code, 0) << f.err;
  const nlohmann::json window = ReadJson(out / "components" / "sliding_window.json");
  ASSERT_TRUE(window.is_object());
  const nlohmann::json& s = window["node"];
  // 10 Hz for 40 s; the window holds 10 s of them (100 or 101 scans).
  EXPECT_GE(s["scans_integrated"].get<int>(), 395) << s.dump(2);
  EXPECT_LE(s["peak_scans"].get<int>(), 101);
  EXPECT_EQ(s["scans_integrated"].get<int>() - s["scans_expired"].get<int>(),
            s["window_scans"].get<int>());
  // Cut at 6, 12, ..., 36 s after the first scan.
  EXPECT_EQ(s["submaps"].get<int>(), 6);
  EXPECT_EQ(s["scans_rejected_stale"].get<int>(), 0);
  EXPECT_EQ(s["scans_rejected_bad_pose"].get<int>(), 0);
  EXPECT_EQ(s["scans_overwritten"].get<int>(), 0);
  EXPECT_GE(s["esdf_updates"].get<int>(), 75);
}

}  // namespace
}  // namespace glocal_test
