// Mapping cost per lidar scan, side by side on the same recorded scans of the maze:
//   BM_OursIntegrateDeintegrate  the sliding window's steady state: IntegrateScan of the new
//                                scan into a window of the last kWindowScans scans and
//                                Deintegrate of the scan that leaves it (the window keeps each
//                                scan's points, pose and changed blocks; the range image is
//                                recomputed from the points)
//   BM_OursIntegrate             integration only, into a map that grows for kResetEvery scans
//   BM_OctoMapInsertPointCloud   octomap::OcTree(0.2)::insertPointCloud of the scan in O with
//                                max range 10 m, the tree reset every kResetEvery scans
//   BM_EsdfWindow/threads:N      EsdfIntegrator::Update (batch) of a window of kWindowScans scans
//                                on 1 and on 2 threads
// The scans come from the simulator flying the generated maze's route (generator maze, seed 1,
// no drift, so O == W), recorded once per process; ours uses the paper's settings (0.2 m voxels,
// 16^3 blocks, 200 x 32 range image, truncation 0.6 m). OctoMap is single-threaded (its OpenMP
// path is not compiled in here) and, unlike ours, does not clear along rays without a return.
// Each benchmark but the ESDF's runs a fixed number of iterations, so every repetition and both
// peers process exactly the same scans. After the runs a summary prints the ratio ours / OctoMap
// of the median time per scan.
//
// Run: bench_mapping --benchmark_repetitions=3 (the medians are the figures to quote)

#include <benchmark/benchmark.h>
#include <octomap/OcTree.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "glocal/common/time.h"
#include "glocal/common/transform.h"
#include "glocal/sensing/simulator.h"
#include "glocal/voxel/esdf.h"
#include "glocal/voxel/projective_integrator.h"
#include "glocal/voxel/voxels.h"

namespace glocal::voxel {
namespace {

constexpr size_t kScans = 200;
constexpr size_t kWindowScans = 100;
constexpr int64_t kResetEvery = 100;
constexpr double kOctoMapResolutionM = 0.2;
constexpr double kOctoMapMaxRangeM = 10.0;

struct RecordedScan {
  std::vector<Eigen::Vector3f> points_S;
  Transform T_O_S;
};

struct Recording {
  std::vector<RecordedScan> scans;
  double path_m = 0.0;
  double mean_points = 0.0;
};

[[noreturn]] void Fail(const std::string& what) {
  std::fprintf(stderr, "bench_mapping: %s\n", what.c_str());
  std::exit(1);
}

// Flies the maze's route waypoint by waypoint at 1 m/s, heading along each leg, and keeps
// every scan until kScans are recorded.
Recording Record() {
  sensing::SensingConfig config;
  config.world.generator.type = "maze";  // default seed; the default drift is level "none"
  auto created = sensing::Simulator::Create(config, /*seed=*/1);
  if (!created.ok()) Fail("simulator: " + created.reason());
  sensing::Simulator& sim = **created;
  const std::vector<Vector3> route = sim.RouteO();
  if (route.size() < 2) Fail("the maze has no route");

  Recording recording;
  sensing::SimulatorOutput out;
  const SimTime step = SimTime::FromSeconds(0.05);
  SimTime now = SimTime::Zero();
  Vector3 position = sim.odometry_pose_O().position();
  size_t waypoint = 0;
  const auto next_leg = [&] {
    if (++waypoint == route.size()) Fail("the route ended before enough scans were recorded");
    const Vector3 leg = route[waypoint] - position;
    sim.SetCommand(Pose4Dof(route[waypoint], std::atan2(leg.y(), leg.x())), 1.0, false);
  };
  next_leg();  // route[0] is the start
  sim.AdvanceTo(now, out);
  while (recording.scans.size() < kScans) {
    for (sensing::ScanSample& scan : out.scans) {
      if (recording.scans.size() < kScans) {
        recording.scans.push_back({std::move(scan.points_S), scan.T_O_S});
      }
    }
    out.clear();
    const Vector3 previous = position;
    position = sim.odometry_pose_O().position();
    recording.path_m += (position - previous).norm();
    if ((route[waypoint] - position).norm() < 0.2) next_leg();
    now += step;
    sim.AdvanceTo(now, out);
  }
  if (sim.collisions() > 0) Fail("the recording flight collided");
  double points = 0.0;
  for (const RecordedScan& s : recording.scans) points += static_cast<double>(s.points_S.size());
  recording.mean_points = points / static_cast<double>(recording.scans.size());
  return recording;
}

const Recording& Scans() {
  static const Recording recording = Record();
  return recording;
}

ProjectiveIntegratorConfig IntegratorConfig(int64_t threads) {
  ProjectiveIntegratorConfig config;
  config.threads = static_cast<int32_t>(threads);
  return config;
}

// The window after integrating scans [0, kWindowScans), and the blocks each scan changed: the
// steady state's starting point and the ESDF benchmark's input. Integration does not depend on
// the thread count.
struct Window {
  TsdfLayer layer{LayerConfig{}};
  std::vector<std::vector<BlockIndex>> blocks;
};

const Window& FullWindow() {
  static const Window window = [] {
    Window w;
    const ProjectiveIntegrator integrator(IntegratorConfig(2));
    for (size_t i = 0; i < kWindowScans; ++i) {
      const RecordedScan& s = Scans().scans[i];
      w.blocks.push_back(integrator.IntegrateScan(s.points_S, s.T_O_S, w.layer).blocks);
    }
    return w;
  }();
  return window;
}

void SetCommonCounters(benchmark::State& state) {
  state.counters["points_per_scan"] = Scans().mean_points;
  state.SetItemsProcessed(state.iterations());  // items = scans
}

void BM_OursIntegrateDeintegrate(benchmark::State& state) {
  const std::vector<RecordedScan>& scans = Scans().scans;
  const ProjectiveIntegrator integrator(IntegratorConfig(state.range(0)));
  TsdfLayer layer = FullWindow().layer;
  // Per scan in the window: its index and the blocks its integration changed.
  std::deque<std::pair<size_t, std::vector<BlockIndex>>> window;
  for (size_t i = 0; i < kWindowScans; ++i) window.emplace_back(i, FullWindow().blocks[i]);
  size_t next = kWindowScans;
  uint64_t integrated = 0;
  uint64_t deintegrated = 0;
  for (auto _ : state) {
    if (next == scans.size()) {
      state.SkipWithError("more iterations than recorded steady-state steps");
      break;
    }
    const RecordedScan& in = scans[next];
    IntegrationResult added = integrator.IntegrateScan(in.points_S, in.T_O_S, layer);
    integrated += added.voxel_updates;
    window.emplace_back(next++, std::move(added.blocks));
    auto [index, blocks] = std::move(window.front());
    window.pop_front();
    const RecordedScan& out = scans[index];
    const RangeImage image = integrator.MakeRangeImage(out.points_S);
    deintegrated +=
        integrator.Deintegrate(image, out.T_O_S, std::move(blocks), layer).voxel_updates;
  }
  SetCommonCounters(state);
  const double updates = static_cast<double>(integrated + deintegrated);
  state.counters["voxel_updates"] = benchmark::Counter(updates, benchmark::Counter::kIsRate);
  state.counters["voxel_updates_per_scan"] =
      benchmark::Counter(updates, benchmark::Counter::kAvgIterations);
  state.counters["deintegrated_per_scan"] =
      benchmark::Counter(static_cast<double>(deintegrated), benchmark::Counter::kAvgIterations);
  state.counters["window_blocks"] = static_cast<double>(layer.num_blocks());
  state.counters["map_MB"] = static_cast<double>(layer.MemoryBytes()) / 1e6;
}
// Exactly the steady-state steps the recording has (scans kWindowScans.. in, 0.. out), so
// every repetition does the same work.
BENCHMARK(BM_OursIntegrateDeintegrate)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Iterations(kScans - kWindowScans)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

void BM_OursIntegrate(benchmark::State& state) {
  const std::vector<RecordedScan>& scans = Scans().scans;
  const ProjectiveIntegrator integrator(IntegratorConfig(state.range(0)));
  TsdfLayer layer(LayerConfig{});
  uint64_t updates = 0;
  int64_t count = 0;
  size_t max_bytes = 0;
  for (auto _ : state) {
    if (count % kResetEvery == 0) {
      state.PauseTiming();
      max_bytes = std::max(max_bytes, layer.MemoryBytes());
      layer.Clear();
      state.ResumeTiming();
    }
    const RecordedScan& s = scans[static_cast<size_t>(count++) % scans.size()];
    updates += integrator.IntegrateScan(s.points_S, s.T_O_S, layer).voxel_updates;
  }
  SetCommonCounters(state);
  state.counters["voxel_updates"] =
      benchmark::Counter(static_cast<double>(updates), benchmark::Counter::kIsRate);
  state.counters["voxel_updates_per_scan"] =
      benchmark::Counter(static_cast<double>(updates), benchmark::Counter::kAvgIterations);
  state.counters["map_MB"] = static_cast<double>(std::max(max_bytes, layer.MemoryBytes())) / 1e6;
}
// Every scan once (two maps of kResetEvery scans), as for OctoMap below.
BENCHMARK(BM_OursIntegrate)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Iterations(kScans)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

void BM_OctoMapInsertPointCloud(benchmark::State& state) {
  const std::vector<RecordedScan>& scans = Scans().scans;
  octomap::OcTree tree(kOctoMapResolutionM);
  octomap::Pointcloud cloud;
  int64_t count = 0;
  size_t max_bytes = 0;
  for (auto _ : state) {
    if (count % kResetEvery == 0) {
      state.PauseTiming();
      max_bytes = std::max(max_bytes, tree.memoryUsage());
      tree.clear();
      state.ResumeTiming();
    }
    const RecordedScan& s = scans[static_cast<size_t>(count++) % scans.size()];
    const Eigen::Matrix3f R = s.T_O_S.linear().cast<float>();
    const Eigen::Vector3f t = s.T_O_S.translation().cast<float>();
    cloud.clear();
    cloud.reserve(s.points_S.size());
    for (const Eigen::Vector3f& p_S : s.points_S) {
      const Eigen::Vector3f p_O = R * p_S + t;
      cloud.push_back(p_O.x(), p_O.y(), p_O.z());
    }
    tree.insertPointCloud(cloud, octomap::point3d(t.x(), t.y(), t.z()), kOctoMapMaxRangeM);
  }
  SetCommonCounters(state);
  state.counters["map_MB"] = static_cast<double>(std::max(max_bytes, tree.memoryUsage())) / 1e6;
}
BENCHMARK(BM_OctoMapInsertPointCloud)
    ->Iterations(kScans)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

void BM_EsdfWindow(benchmark::State& state) {
  const TsdfLayer& tsdf = FullWindow().layer;
  EsdfConfig config;
  config.threads = static_cast<int32_t>(state.range(0));
  const EsdfIntegrator esdf_integrator(config);
  EsdfLayer esdf(tsdf.config());
  uint64_t voxels = 0;
  for (auto _ : state) voxels += esdf_integrator.Update(tsdf, esdf).voxels;
  state.counters["blocks"] = static_cast<double>(tsdf.num_blocks());
  state.counters["esdf_voxels"] =
      benchmark::Counter(static_cast<double>(voxels), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EsdfWindow)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// The console output, plus the real time per iteration of every benchmark (the median over
// repetitions when there are repetitions) for the summary.
class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  using benchmark::ConsoleReporter::ConsoleReporter;

  void ReportRuns(const std::vector<Run>& runs) override {
    benchmark::ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.error_occurred) continue;
      const bool median = run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
      if (!median && run.run_type != Run::RT_Iteration) continue;
      std::string key = run.run_name.function_name;
      if (!run.run_name.args.empty()) key += "/" + run.run_name.args;
      Entry& entry = entries_[key];
      if (median || !entry.median) {
        entry.median = median;
        const double unit = benchmark::GetTimeUnitMultiplier(run.time_unit);
        entry.seconds = run.GetAdjustedRealTime() / unit;
        entry.cpu_seconds = run.GetAdjustedCPUTime() / unit;
        const auto updates = run.counters.find("voxel_updates_per_scan");
        entry.updates_per_scan = updates == run.counters.end() ? 0.0 : updates->second.value;
      }
    }
  }

  void PrintSummary() const {
    const auto octomap = entries_.find("BM_OctoMapInsertPointCloud");
    if (octomap == entries_.end()) return;
    const Entry& peer = octomap->second;
    // Real time is what a window pays per scan; CPU time (of the benchmark thread, so not of
    // the integrator's workers) shows how much of it a loaded machine added.
    std::printf("\n%s time per scan, ours / OctoMap OcTree(%.1f) insertPointCloud:\n",
                peer.median ? "Median" : "Single-run", kOctoMapResolutionM);
    std::printf("  %-38s %9s %9s %11s %10s %16s\n", "", "real ms", "cpu ms", "ratio real",
                "ratio cpu", "voxel updates/s");
    std::printf("  %-38s %9.3f %9.3f\n", "BM_OctoMapInsertPointCloud", peer.seconds * 1e3,
                peer.cpu_seconds * 1e3);
    for (const auto& [name, entry] : entries_) {
      if (name.rfind("BM_Ours", 0) != 0) continue;
      std::printf("  %-38s %9.3f %9.3f %11.2f %10.2f %16.3g\n", name.c_str(), entry.seconds * 1e3,
                  entry.cpu_seconds * 1e3, entry.seconds / peer.seconds,
                  entry.cpu_seconds / peer.cpu_seconds, entry.updates_per_scan / entry.seconds);
    }
    const Recording& r = Scans();
    std::printf("  (%zu scans over %.1f m of the maze route, %.0f points per scan on average)\n",
                r.scans.size(), r.path_m, r.mean_points);
  }

 private:
  struct Entry {
    double seconds = 0.0;
    double cpu_seconds = 0.0;  // of the calling thread only
    double updates_per_scan = 0.0;
    bool median = false;
  };
  std::map<std::string, Entry> entries_;
};

}  // namespace
}  // namespace glocal::voxel

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  using Reporter = glocal::voxel::SummaryReporter;
  Reporter reporter(isatty(STDOUT_FILENO) ? Reporter::OO_ColorTabular : Reporter::OO_Tabular);
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.PrintSummary();
  benchmark::Shutdown();
  return 0;
}
