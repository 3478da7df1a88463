// Global frontier update time as the map grows: Ours (FrontierTracker) beside the paper's two
// comparison methods, on the same submaps (reference §7.3, issue 6):
//   BM_OursArrival/N     the N-th submap arrives (candidates computed beforehand, as the
//                        service does on arrival) and the set is updated: AddSubmap + Update,
//                        N - 1 submaps already placed
//   BM_OursAllMoved/N    after a pose-graph solve moved every one of the N submaps by 0.3 m and
//                        1.5 degrees: SetPoses + Update (every submap re-placed, everything
//                        re-checked: Ours' worst case)
//   BM_Merged/N          MergedFrontiers from scratch (fuse all N, search the fused volume)
//   BM_Submap/N          SubmapFrontierSearch from scratch (every voxel asks its submaps)
//   BM_Candidates        ComputeSubmapFrontiers of one submap (the per-arrival cost)
// N = 10, 25, 50, 100: the first N submaps of the maze route flight (simulator, drift free,
// lidar at 10 Hz, sliding window cutting submaps as in a mission). After the runs a summary fits
// time ~ N^p per method (least squares in log-log over the N) and prints p and the speed-up of
// Ours over Merged at each N.
//
// Run: bench_frontiers --benchmark_repetitions=3 (quote the medians)

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include "glocal/frontiers/frontier_baselines.h"
#include "glocal/frontiers/frontier_tracker.h"
#include "glocal/frontiers/submap_frontiers.h"
#include "glocal/sensing/simulator.h"
#include "glocal/sliding_window/sliding_window.h"

namespace glocal::frontiers {
namespace {

constexpr size_t kMaxSubmaps = 100;
constexpr double kControlStepS = 0.05;
constexpr double kWaypointReachedM = 0.2;
constexpr double kMaxFlightS = 1500.0;

[[noreturn]] void Fail(const std::string& what) {
  std::fprintf(stderr, "bench_frontiers: %s\n", what.c_str());
  std::exit(1);
}

struct Recording {
  std::vector<voxel::Submap> submaps;
  std::vector<SubmapFrontiers> frontiers;
  double flight_s = 0.0;
};

// Flies the maze generator's route at 1 m/s until kMaxSubmaps submaps are cut.
Recording Record() {
  sensing::SensingConfig config;
  config.world.generator.type = "maze";
  auto created = sensing::Simulator::Create(config, /*seed=*/1);
  if (!created.ok()) Fail("simulator: " + created.reason());
  sensing::Simulator& sim = **created;
  sliding_window::SlidingWindowConfig window_config;
  window_config.expiry.policy = "time";
  sliding_window::SlidingWindow window(window_config);
  const std::vector<Vector3> route = sim.RouteO();
  size_t waypoint = 0;
  const auto next_leg = [&] {
    if (++waypoint >= route.size())
      Fail("the maze route ended before " + std::to_string(kMaxSubmaps) + " submaps");
    const Vector3 leg = route[waypoint] - sim.odometry_pose_O().position();
    sim.SetCommand(Pose4Dof(route[waypoint], std::atan2(leg.y(), leg.x())), 1.0, false);
  };
  next_leg();
  Recording r;
  sensing::SimulatorOutput out;
  SimTime now = SimTime::Zero();
  sim.AdvanceTo(now, out);
  while (r.submaps.size() < kMaxSubmaps) {
    for (const sensing::ScanSample& scan : out.scans) {
      if (Status s = window.AddScan(scan.stamp, scan.T_O_S, scan.points_S); !s.ok()) {
        Fail("window: " + s.reason());
      }
      if (std::optional<voxel::Submap> cut = window.CutSubmapIfDue(scan.stamp)) {
        r.submaps.push_back(std::move(*cut));
      }
    }
    out.clear();
    if (now.seconds() > kMaxFlightS) Fail("no " + std::to_string(kMaxSubmaps) + " submaps");
    if ((route[waypoint] - sim.odometry_pose_O().position()).norm() < kWaypointReachedM) {
      next_leg();
    }
    now += SimTime::FromSeconds(kControlStepS);
    sim.AdvanceTo(now, out);
  }
  if (sim.collisions() != 0) Fail("the route flight collided");
  r.submaps.erase(r.submaps.begin() + kMaxSubmaps, r.submaps.end());
  for (const voxel::Submap& s : r.submaps) {
    r.frontiers.push_back(ComputeSubmapFrontiers(s, CandidateConfig{}));
  }
  r.flight_s = now.seconds();
  return r;
}

const Recording& Flight() {
  static const Recording r = Record();
  return r;
}

// A tracker holding the first n submaps, updated.
FrontierTracker TrackerWith(size_t n) {
  FrontierTracker tracker{FrontierTrackerConfig{}};
  for (size_t i = 0; i < n; ++i) {
    if (Status s = tracker.AddSubmap(Flight().frontiers[i]); !s.ok()) Fail(s.reason());
  }
  tracker.Update(nullptr);
  return tracker;
}

std::map<uint32_t, const voxel::Submap*> FirstSubmaps(size_t n) {
  std::map<uint32_t, const voxel::Submap*> out;
  for (size_t i = 0; i < n; ++i) out.emplace(Flight().submaps[i].id, &Flight().submaps[i]);
  return out;
}

void Count(benchmark::State& state, const FrontierSet& set) {
  state.counters["clusters"] = static_cast<double>(set.clusters.size());
  state.counters["active"] = static_cast<double>(set.active);
  state.counters["candidates"] = static_cast<double>(set.candidates);
}

void BM_OursArrival(benchmark::State& state) {
  const size_t n = static_cast<size_t>(state.range(0));
  FrontierSet set;
  double add_s = 0.0, update_s = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    // Built as the service builds it, not copied: a copy's containers have no spare capacity,
    // so its first new candidate would reallocate all of them (measured at 100 submaps: an
    // arrival took 4.69 ms on a copy, 4.05 ms on a built tracker).
    FrontierTracker tracker = TrackerWith(n - 1);
    SubmapFrontiers arrival = Flight().frontiers[n - 1];
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    if (Status s = tracker.AddSubmap(std::move(arrival)); !s.ok()) Fail(s.reason());
    const auto t1 = std::chrono::steady_clock::now();
    set = tracker.Update(nullptr);
    const auto t2 = std::chrono::steady_clock::now();
    add_s += std::chrono::duration<double>(t1 - t0).count();
    update_s += std::chrono::duration<double>(t2 - t1).count();
    state.PauseTiming();
    benchmark::DoNotOptimize(set);
    { const FrontierTracker discard = std::move(tracker); }
    state.ResumeTiming();
  }
  Count(state, set);
  // Where an arrival's time goes: placing the submap, then the window check and clustering.
  const double runs = static_cast<double>(state.iterations());
  state.counters["add_ms"] = add_s * 1e3 / runs;
  state.counters["update_ms"] = update_s * 1e3 / runs;
}

void BM_OursAllMoved(benchmark::State& state) {
  const size_t n = static_cast<size_t>(state.range(0));
  FrontierTracker tracker = TrackerWith(n);
  std::map<uint32_t, Pose4Dof> original, moved;
  for (size_t i = 0; i < n; ++i) {
    const voxel::Submap& s = Flight().submaps[i];
    original.emplace(s.id, s.T_O_M);
    moved.emplace(s.id, s.T_O_M * Pose4Dof(Vector3(0.3, 0.0, 0.0), 1.5 * std::numbers::pi / 180));
  }
  bool flip = false;
  FrontierSet set;
  for (auto _ : state) {
    flip = !flip;
    tracker.SetPoses(flip ? moved : original);
    set = tracker.Update(nullptr);
    benchmark::DoNotOptimize(set);
  }
  Count(state, set);
  state.counters["rechecked"] = static_cast<double>(set.rechecked);
}

void BM_Merged(benchmark::State& state) {
  const size_t n = static_cast<size_t>(state.range(0));
  const FrontierTracker tracker = TrackerWith(n);
  const auto submaps = FirstSubmaps(n);
  const std::map<uint32_t, Pose4Dof> poses = tracker.placed_poses();
  FrontierSet set;
  for (auto _ : state) {
    set = MergedFrontiers(submaps, poses, FrontierTrackerConfig{}, nullptr);
    benchmark::DoNotOptimize(set);
  }
  Count(state, set);
}

void BM_Submap(benchmark::State& state) {
  const size_t n = static_cast<size_t>(state.range(0));
  const FrontierTracker tracker = TrackerWith(n);
  const auto submaps = FirstSubmaps(n);
  const std::map<uint32_t, Pose4Dof> poses = tracker.placed_poses();
  FrontierSet set;
  for (auto _ : state) {
    set = SubmapFrontierSearch(submaps, poses, tracker.spatial_index(), FrontierTrackerConfig{},
                               nullptr);
    benchmark::DoNotOptimize(set);
  }
  Count(state, set);
}

void BM_Candidates(benchmark::State& state) {
  size_t i = 0;
  for (auto _ : state) {
    SubmapFrontiers f = ComputeSubmapFrontiers(Flight().submaps[i], CandidateConfig{});
    benchmark::DoNotOptimize(f);
    i = (i + 1) % Flight().submaps.size();
  }
}

void Sizes(benchmark::internal::Benchmark* b) {
  for (int64_t n : {10, 25, 50, 100}) b->Arg(n);
  b->UseRealTime()->Unit(benchmark::kMillisecond);
}

// A fixed count: every iteration builds the tracker of n - 1 submaps first (untimed).
BENCHMARK(BM_OursArrival)->Apply(Sizes)->Iterations(20);
BENCHMARK(BM_OursAllMoved)->Apply(Sizes);
BENCHMARK(BM_Merged)->Apply(Sizes);
BENCHMARK(BM_Submap)->Apply(Sizes);
BENCHMARK(BM_Candidates)->UseRealTime()->Unit(benchmark::kMillisecond);

// The console table, then per method the exponent p of time ~ N^p and Ours' speed-ups.
class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  using benchmark::ConsoleReporter::ConsoleReporter;

  void ReportRuns(const std::vector<Run>& runs) override {
    benchmark::ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.error_occurred || run.run_name.args.empty()) continue;
      const bool median = run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
      if (!median && run.run_type != Run::RT_Iteration) continue;
      Entry& e = times_[run.run_name.function_name][std::stoi(run.run_name.args)];
      if (median || !e.median) {
        e.median = median;
        e.seconds = run.GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(run.time_unit);
      }
    }
  }

  void PrintSummary() const {
    std::printf("\n%zu submaps of the maze route flight (%.0f s of flight)\n",
                Flight().submaps.size(), Flight().flight_s);
    std::printf("  %-16s %8s   time (ms) at N = 10, 25, 50, 100\n", "method", "p");
    for (const auto& [name, by_n] : times_) {
      double sx = 0, sy = 0, sxx = 0, sxy = 0;
      for (const auto& [n, e] : by_n) {
        const double x = std::log(n), y = std::log(e.seconds);
        sx += x, sy += y, sxx += x * x, sxy += x * y;
      }
      const double k = static_cast<double>(by_n.size());
      const double p = k >= 2 ? (k * sxy - sx * sy) / (k * sxx - sx * sx) : std::nan("");
      std::printf("  %-16s %8.2f  ", name.c_str(), p);
      for (const auto& [n, e] : by_n) std::printf(" %10.3f", e.seconds * 1e3);
      std::printf("\n");
    }
    const auto merged = times_.find("BM_Merged");
    if (merged == times_.end()) return;
    for (const char* ours : {"BM_OursArrival", "BM_OursAllMoved"}) {
      const auto it = times_.find(ours);
      if (it == times_.end()) continue;
      std::printf("  speed-up of %s over Merged:", ours);
      for (const auto& [n, e] : it->second) {
        const auto m = merged->second.find(n);
        if (m != merged->second.end())
          std::printf("  N=%d x%.1f", n, m->second.seconds / e.seconds);
      }
      std::printf("\n");
    }
  }

 private:
  struct Entry {
    double seconds = 0.0;
    bool median = false;
  };
  std::map<std::string, std::map<int, Entry>> times_;
};

}  // namespace
}  // namespace glocal::frontiers

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  using Reporter = glocal::frontiers::SummaryReporter;
  Reporter reporter(isatty(STDOUT_FILENO) ? Reporter::OO_ColorTabular : Reporter::OO_Tabular);
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.PrintSummary();
  benchmark::Shutdown();
  return 0;
}
