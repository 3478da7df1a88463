// Local area cost as the mission grows, and the paper's "No Local Area" ablation beside it:
//   BM_LocalAreaUpdate/N/R     one LocalArea::Update per step in steady state: the window moves
//                              by one submap (ping-pong over the newest real submaps), the
//                              submap just finished arrives (a copy of the newest one's data
//                              under a new id, inserted in the index) and is merged, and the
//                              arrival of kStay steps ago leaves (removed from the index) and is
//                              removed; N submaps in the collection, R % of the copies stacked
//                              at the window region (revisits). Index upkeep is not timed here
//                              (see BM_IndexInsertRemove)
//   BM_LocalAreaRemerge/N/T    the burst after a pose-graph optimization: every merged submap
//                              moved by 0.3 m (poses alternate between two sets, both indexed
//                              beforehand), so each Update re-merges all of them; on T threads
//   BM_QueryLocalArea/N        StateAt on a fixed set of points in the window's blocks, on the
//   BM_QuerySubmaps/N          merged layer vs asking the index and every submap (SubmapQuery)
//   BM_IndexInsertRemove/N     voxel::SpatialIndex::Insert + Remove of one submap, N indexed
//
// The collection: the real submaps of the first 120 s of the maze route flight (drift free,
// ~20 submaps, ids 0, 1, ... at their true poses); for N = 10 only the first 10. Larger N add
// copies of the real ones (round robin over the originals, data shared, distinct ids), as a
// long mission would have: each copy is, with probability R % (seeded), a revisit stacked on
// its original with a small pose error (sigma 0.2 m, 2 degrees: a revisit under drift), and
// otherwise far away, in whole copies of the flight translated by 300 m per copy round (the
// mission exploring elsewhere). The window is the newest two real submaps' observed blocks in
// O; steps move it over the newest 6 real submaps.
//
// Run: bench_local_area --benchmark_repetitions=3 (quote the medians)

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "glocal/common/random.h"
#include "glocal/submaps/local_area.h"
#include "glocal/submaps/submap_query.h"
#include "glocal/voxel/spatial_index.h"
#include "test_support.h"

namespace glocal::submaps {
namespace {

constexpr double kFlightS = 120.0;
constexpr size_t kWindowPositions = 6;  // the window moves over the newest 6 real submaps
constexpr int64_t kSteps = 2 * (kWindowPositions - 1);  // one ping-pong cycle, twice over
constexpr int64_t kStay = 3;  // an arrival stays in the overlap set for this many steps
constexpr uint32_t kArrivals = kStay + 2 * kSteps;
constexpr int kQueryPoints = 20000;

[[noreturn]] void Fail(const std::string& what) {
  std::fprintf(stderr, "bench_local_area: %s\n", what.c_str());
  std::exit(1);
}

struct Mission {
  const std::vector<ProcessedSubmap>* real = nullptr;
  uint32_t num_real = 0;           // real submaps in the collection
  uint32_t num_submaps = 0;        // N, the collection before arrivals
  std::vector<uint32_t> original;  // id -> index into *real
  std::map<uint32_t, Pose4Dof> poses;
  std::map<uint32_t, Pose4Dof> moved_poses;  // every pose 0.3 m away
  std::unique_ptr<voxel::SpatialIndex> index;
  std::unique_ptr<voxel::SpatialIndex> moved_index;
  SubmapLookup lookup;

  const ProcessedSubmap& at(uint32_t id) const { return (*real)[original[id]]; }

  // The window when the newest real submap is `newest`: its and its predecessor's blocks in O.
  std::vector<voxel::BlockIndex> Window(uint32_t newest) const {
    std::vector<voxel::BlockIndex> out;
    for (uint32_t id : {newest - 1, newest}) {
      const voxel::Grid& g = at(id).grid();
      for (const auto& [block, bits] : at(id).observed) {
        const Eigen::Vector3d centre = g.BlockOrigin(block).array() + 0.5 * g.block_size();
        out.push_back(g.BlockOfPoint(poses.at(id) * centre));
      }
    }
    std::sort(out.begin(), out.end(), voxel::IndexLess);
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }
  // The newest real submap at ping-pong step k.
  uint32_t NewestAt(int64_t k) const {
    const int64_t period = 2 * (kWindowPositions - 1);
    const int64_t phase = k % period;
    const int64_t offset = phase < static_cast<int64_t>(kWindowPositions) ? phase : period - phase;
    return num_real - static_cast<uint32_t>(kWindowPositions) + static_cast<uint32_t>(offset);
  }
};

const Mission& GetMission(int64_t num_submaps, int64_t revisit_percent) {
  static std::map<std::pair<int64_t, int64_t>, std::unique_ptr<Mission>> cache;
  auto& slot = cache[{num_submaps, revisit_percent}];
  if (slot) return *slot;
  slot = std::make_unique<Mission>();
  Mission& m = *slot;
  m.real = &test::MazeSubmaps(kFlightS);
  if (m.real->size() < 10) Fail("the flight gave fewer than 10 submaps");
  m.num_real = static_cast<uint32_t>(std::min<size_t>(m.real->size(), num_submaps));
  m.num_submaps = static_cast<uint32_t>(num_submaps);
  Rng rng(1, "bench/local_area/revisits");
  const double deg = std::numbers::pi / 180.0;
  for (uint32_t id = 0; id < num_submaps; ++id) {
    const uint32_t o = id % m.num_real;
    const Pose4Dof truth = (*m.real)[o].submap.T_O_M;
    Pose4Dof pose = truth;
    if (id >= m.num_real) {
      const uint32_t copy = id - m.num_real;
      if (rng.Bernoulli(static_cast<double>(revisit_percent) / 100.0)) {
        pose = truth * Pose4Dof(Eigen::Vector3d(rng.Normal(0, 0.2), rng.Normal(0, 0.2), 0.0),
                                rng.Normal(0, 2 * deg));
      } else {
        const double round = 1.0 + static_cast<double>(copy / m.num_real);
        pose = Pose4Dof(truth.position() + Eigen::Vector3d(300.0 * round, 0.0, 0.0), truth.yaw());
      }
    }
    m.original.push_back(o);
    m.poses.emplace(id, pose);
    m.moved_poses.emplace(id,
                          Pose4Dof(pose.position() + Eigen::Vector3d(0.3, 0.0, 0.0), pose.yaw()));
  }
  // Arrivals (ids N.., not indexed here): the data of the newest real submap at each step.
  for (uint32_t k = 0; k < kArrivals; ++k) {
    const uint32_t o = m.NewestAt(k);
    m.original.push_back(o);
    m.poses.emplace(m.original.size() - 1, (*m.real)[o].submap.T_O_M);
    m.moved_poses.emplace(m.original.size() - 1, (*m.real)[o].submap.T_O_M);
  }
  m.index = std::make_unique<voxel::SpatialIndex>(voxel::SpatialIndexConfig{});
  m.moved_index = std::make_unique<voxel::SpatialIndex>(voxel::SpatialIndexConfig{});
  for (const auto& [id, pose] : m.poses) {
    if (id >= num_submaps) break;
    m.index->Insert(id, pose, m.at(id).grid(), m.at(id).ObservedBlocks());
    m.moved_index->Insert(id, m.moved_poses.at(id), m.at(id).grid(), m.at(id).ObservedBlocks());
  }
  const Mission* self = &m;
  m.lookup = [self](uint32_t id) -> const ProcessedSubmap* {
    return id < self->original.size() ? &self->at(id) : nullptr;
  };
  return m;
}

const voxel::LayerConfig& Layer() { return test::MazeSubmaps(kFlightS)[0].submap.tsdf.config(); }

void BM_LocalAreaUpdate(benchmark::State& state) {
  const Mission& m = GetMission(state.range(0), state.range(1));
  voxel::SpatialIndex index = *m.index;  // this run's arrivals come and go in a copy
  LocalArea area(Layer(), LocalAreaConfig{});
  const auto prepare_step = [&](int64_t k) {
    const uint32_t arrival = m.num_submaps + static_cast<uint32_t>(k);
    index.Insert(arrival, m.poses.at(arrival), m.at(arrival).grid(),
                 m.at(arrival).ObservedBlocks());
    if (k >= kStay) index.Remove(arrival - kStay);
    return m.Window(m.NewestAt(k));
  };
  // The first kStay steps fill the pipeline, untimed.
  int64_t k = 0;
  for (; k < kStay; ++k) {
    if (!area.Update(prepare_step(k), m.poses, m.lookup, index).ok()) Fail("warm-up failed");
  }
  double merges = 0.0, merged = 0.0, blocks = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    const std::vector<voxel::BlockIndex> window = prepare_step(k);
    state.ResumeTiming();
    Result<LocalAreaUpdate> u = area.Update(window, m.poses, m.lookup, index);
    if (!u.ok()) {
      state.SkipWithError(u.reason().c_str());
      break;
    }
    merges += static_cast<double>(u->integrated.size() + u->deintegrated.size() +
                                  2 * u->reintegrated.size());
    merged += static_cast<double>(area.merged_poses().size());
    blocks += static_cast<double>(area.layer().num_blocks());
    ++k;
  }
  const double steps = static_cast<double>(k - kStay);
  state.counters["merges_per_step"] = merges / steps;
  state.counters["merged_submaps"] = merged / steps;
  state.counters["blocks"] = blocks / steps;
}
BENCHMARK(BM_LocalAreaUpdate)
    ->ArgNames({"submaps", "revisit_pct"})
    ->Args({10, 0})
    ->Args({100, 0})
    ->Args({500, 0})
    ->Args({100, 10})
    ->Args({500, 10})
    ->Iterations(kSteps)
    ->Unit(benchmark::kMillisecond);

void BM_LocalAreaRemerge(benchmark::State& state) {
  const Mission& m = GetMission(state.range(0), 10);
  const std::vector<voxel::BlockIndex> window = m.Window(m.num_real - 1);
  LocalAreaConfig config;
  config.threads = static_cast<int32_t>(state.range(1));
  LocalArea area(Layer(), config);
  if (!area.Update(window, m.poses, m.lookup, *m.index).ok()) Fail("first update failed");
  int64_t k = 0;
  double remerged = 0.0;
  for (auto _ : state) {
    const bool moved = k % 2 == 0;
    Result<LocalAreaUpdate> u = area.Update(window, moved ? m.moved_poses : m.poses, m.lookup,
                                            moved ? *m.moved_index : *m.index);
    if (!u.ok()) {
      state.SkipWithError(u.reason().c_str());
      break;
    }
    remerged += static_cast<double>(u->reintegrated.size());
    ++k;
  }
  state.counters["remerged_per_step"] = remerged / static_cast<double>(k);
}
BENCHMARK(BM_LocalAreaRemerge)
    ->ArgNames({"submaps", "threads"})
    ->ArgsProduct({{10, 100, 500}, {1, 2}})
    ->Iterations(4)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Points spread uniformly over the newest window's blocks (fixed seed).
std::vector<Eigen::Vector3d> QueryPoints(const Mission& m) {
  const std::vector<voxel::BlockIndex> window = m.Window(m.num_real - 1);
  const voxel::Grid grid(Layer());
  Rng rng(2, "bench/local_area/points");
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < kQueryPoints; ++i) {
    const voxel::BlockIndex& b = window[rng.UniformIndex(window.size())];
    points.push_back(grid.BlockOrigin(b) + Eigen::Vector3d(rng.Uniform(0, grid.block_size()),
                                                           rng.Uniform(0, grid.block_size()),
                                                           rng.Uniform(0, grid.block_size())));
  }
  return points;
}

void RunQueries(benchmark::State& state, const LocalMapView& view,
                const std::vector<Eigen::Vector3d>& points) {
  int64_t observed = 0;
  for (auto _ : state) {
    observed = 0;
    for (const Eigen::Vector3d& p : points) {
      const voxel::VoxelState s = view.StateAt(p);
      observed += s != voxel::VoxelState::kUnknown;
      benchmark::DoNotOptimize(s);
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(points.size()));
  state.counters["observed_frac"] =
      static_cast<double>(observed) / static_cast<double>(points.size());
}

void BM_QueryLocalArea(benchmark::State& state) {
  const Mission& m = GetMission(state.range(0), 10);
  LocalArea area(Layer(), LocalAreaConfig{});
  if (!area.Update(m.Window(m.num_real - 1), m.poses, m.lookup, *m.index).ok()) {
    Fail("update failed");
  }
  RunQueries(state, area, QueryPoints(m));
}
BENCHMARK(BM_QueryLocalArea)
    ->ArgName("submaps")
    ->Arg(10)
    ->Arg(100)
    ->Arg(500)
    ->Unit(benchmark::kMicrosecond);

void BM_QuerySubmaps(benchmark::State& state) {
  const Mission& m = GetMission(state.range(0), 10);
  const SubmapQuery query(Layer(), SubmapQueryConfig{}, *m.index, m.poses, m.lookup);
  RunQueries(state, query, QueryPoints(m));
}
BENCHMARK(BM_QuerySubmaps)
    ->ArgName("submaps")
    ->Arg(10)
    ->Arg(100)
    ->Arg(500)
    ->Unit(benchmark::kMicrosecond);

void BM_IndexInsertRemove(benchmark::State& state) {
  const Mission& m = GetMission(state.range(0), 10);
  voxel::SpatialIndex index = *m.index;
  const uint32_t arrival = m.num_submaps;
  for (auto _ : state) {
    index.Insert(arrival, m.poses.at(arrival), m.at(arrival).grid(),
                 m.at(arrival).ObservedBlocks());
    index.Remove(arrival);
  }
  state.counters["cells"] = static_cast<double>(index.num_cells());
}
BENCHMARK(BM_IndexInsertRemove)
    ->ArgName("submaps")
    ->Arg(10)
    ->Arg(100)
    ->Arg(500)
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace glocal::submaps

BENCHMARK_MAIN();
