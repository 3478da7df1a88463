// Pose-graph optimization time against the number of submaps:
//   BM_Optimize/N/C/S/W/P one PoseGraph::Optimize from the drifted odometry estimates: N submaps,
//                       odometry + registration edges, C = 1 adds loop closures (so the
//                       registration-free pre-optimization runs too), S = 0 sparse normal
//                       Cholesky, 1 sparse Schur, W = registration.window_submaps (0: every
//                       overlapping pair registered; 15, the default: only pairs with one of the
//                       newest 15 submaps, older pairs frozen at their relative pose — here the
//                       drifted one, so compare W runs by time, not by tile_rms_after), P =
//                       registration.max_points_per_edge (1000, the default; fewer points
//                       cost less per iteration, compare tile_rms_after at equal W). Each
//                       iteration optimizes a fresh copy of the same graph (copy not timed), so
//                       every run starts from the same state.
//
// The graphs: the real submaps of the first 120 s of the maze route flight (20 submaps, drift
// free) are tiled. Tile k holds a copy of every one of them under ids 20 k + j, translated by
// k * 500 m along x in the odometry frame (the maze is 40 m across, so tiles never overlap: a
// long mission exploring ever new ground). The chain of all tiles then gets drift-like pose
// errors (test::DriftedPoses, 0.05 m / 0.02 m / 0.01 rad per submap), so the odometry edge from
// one tile's last submap to the next tile's first is a long (500 m) but ordinary measurement.
// Registration pairs are the pairs whose observed bounds intersect at the drifted poses (only
// submaps of one tile), as the spatial index would give them; loop closures (C = 1) are the
// true relative poses of the 3 overlapping pairs per tile farthest apart in id (>= 3), with
// small noise. N = 10 uses the first 10 submaps of one tile. The copies carry the TSDF, its
// compact distances, isosurface, normals and bounds, not the ESDF (the graph never reads it), to
// bound memory (~4 MB per copy). The solver time cap is lifted to 120 s so the numbers show the
// time to convergence; the counter time_capped_at_4s says whether the default 4 s cap would have
// cut the solve.
//
// Run: bench_pose_graph --benchmark_repetitions=3 (quote the medians)

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "glocal/common/random.h"
#include "glocal/submaps/pose_graph.h"
#include "test_support.h"

namespace glocal::submaps {
namespace {

constexpr double kFlightS = 120.0;
constexpr double kTileSpacingM = 500.0;
constexpr int kClosuresPerTile = 3;

[[noreturn]] void Fail(const std::string& what) {
  std::fprintf(stderr, "bench_pose_graph: %s\n", what.c_str());
  std::exit(1);
}

struct Scenario {
  std::map<uint32_t, ProcessedSubmap> submaps;  // stable addresses for the graph
  std::vector<Pose4Dof> truth;
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  std::vector<RelativePoseEdge> closures;
};

std::vector<std::pair<uint32_t, uint32_t>> OverlappingPairs(
    const std::map<uint32_t, ProcessedSubmap>& submaps) {
  std::vector<std::pair<uint32_t, Eigen::AlignedBox3d>> boxes;
  for (const auto& [id, s] : submaps) {
    Eigen::AlignedBox3d box;
    const Eigen::AlignedBox3d local = s.observed_bounds_M.cast<double>();
    for (int c = 0; c < 8; ++c) {
      box.extend(s.submap.T_O_M * local.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)));
    }
    boxes.emplace_back(id, box);
  }
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  for (size_t a = 0; a < boxes.size(); ++a) {
    for (size_t b = a + 1; b < boxes.size(); ++b) {
      if (boxes[a].second.intersects(boxes[b].second)) {
        pairs.emplace_back(boxes[a].first, boxes[b].first);
      }
    }
  }
  return pairs;
}

const Scenario& GetScenario(int64_t n) {
  static std::map<int64_t, std::unique_ptr<Scenario>> cache;
  if (auto it = cache.find(n); it != cache.end()) return *it->second;
  // Only one large scenario is kept at a time (memory).
  cache.clear();
  const std::vector<ProcessedSubmap>& flight = test::MazeSubmaps(kFlightS);
  const size_t tile = flight.size();
  if (tile < 10) Fail("the maze flight gave fewer than 10 submaps");
  auto scenario = std::make_unique<Scenario>();
  std::vector<Pose4Dof> truth;
  for (int64_t i = 0; i < n; ++i) {
    const size_t k = static_cast<size_t>(i) / tile;
    const Pose4Dof offset(Eigen::Vector3d(kTileSpacingM * static_cast<double>(k), 0.0, 0.0), 0.0);
    truth.push_back(offset * flight[static_cast<size_t>(i) % tile].submap.T_O_M);
  }
  const std::vector<Pose4Dof> drifted = test::DriftedPoses(truth, 0.05, 0.02, 0.01, 1);
  for (int64_t i = 0; i < n; ++i) {
    const ProcessedSubmap& original = flight[static_cast<size_t>(i) % tile];
    ProcessedSubmap copy{.submap = original.submap,
                         .esdf = voxel::EsdfLayer(original.esdf.config()),
                         .distances = original.distances,
                         .surface_M = original.surface_M,
                         .surface_normals_M = original.surface_normals_M,
                         .observed_bounds_M = original.observed_bounds_M};
    copy.submap.id = static_cast<uint32_t>(i);
    copy.submap.T_O_M = drifted[static_cast<size_t>(i)];
    scenario->submaps.emplace(copy.submap.id, std::move(copy));
  }
  scenario->truth = truth;
  scenario->pairs = OverlappingPairs(scenario->submaps);

  // Per tile: the overlapping pairs farthest apart in id (by the truth).
  Rng rng(2, "bench/pose_graph/closures");
  const Eigen::Matrix4d information = PoseGraphConfig{}.LoopClosureInformation();
  std::map<size_t, std::vector<std::pair<uint32_t, uint32_t>>> by_tile;
  for (const auto& [a, b] : scenario->pairs) {
    if (b - a >= 3) by_tile[a / tile].emplace_back(a, b);
  }
  for (auto& [k, candidates] : by_tile) {
    std::stable_sort(candidates.begin(), candidates.end(), [](const auto& x, const auto& y) {
      return x.second - x.first > y.second - y.first;
    });
    for (size_t c = 0; c < candidates.size() && c < kClosuresPerTile; ++c) {
      const auto [a, b] = candidates[c];
      const Pose4Dof noise(
          Eigen::Vector3d(rng.Normal(0, 0.02), rng.Normal(0, 0.02), rng.Normal(0, 0.01)),
          rng.Normal(0, 0.003));
      scenario->closures.push_back({.id_a = a,
                                    .id_b = b,
                                    .T_a_b = truth[a].Inverse() * truth[b] * noise,
                                    .information = information});
    }
  }
  return *cache.emplace(n, std::move(scenario)).first->second;
}

// Within each tile, relative to the tile's first submap: the consistency registration and
// loop closures restore. (Where a tile sits as a whole rests on the one odometry edge to it, and
// its yaw error times the 500 m lever would swamp the number.)
double RmsPositionError(const PoseGraph& graph, const std::vector<Pose4Dof>& truth, size_t tile) {
  double sum = 0.0;
  const std::map<uint32_t, Pose4Dof> estimates = graph.Estimates();
  for (const auto& [id, pose] : estimates) {
    const uint32_t first = static_cast<uint32_t>(id / tile * tile);
    const Eigen::Vector3d a = (estimates.at(first).Inverse() * pose).position();
    const Eigen::Vector3d b = (truth[first].Inverse() * truth[id]).position();
    sum += (a - b).squaredNorm();
  }
  return std::sqrt(sum / static_cast<double>(estimates.size()));
}

void BM_Optimize(benchmark::State& state) {
  const int64_t n = state.range(0);
  const bool with_closures = state.range(1) != 0;
  const Scenario& scenario = GetScenario(n);
  PoseGraphConfig config;
  config.solver.max_time_s = 120.0;
  config.solver.linear_solver = state.range(2) != 0 ? "sparse_schur" : "sparse_normal_cholesky";
  config.registration.window_submaps = static_cast<int32_t>(state.range(3));
  config.registration.max_points_per_edge = static_cast<int32_t>(state.range(4));
  PoseGraph base(config);
  for (const auto& [id, s] : scenario.submaps) {
    if (!base.AddSubmap(s).ok()) Fail("AddSubmap failed");
  }
  if (!base.SetRegistrationPairs(scenario.pairs).ok()) Fail("SetRegistrationPairs failed");
  if (with_closures) {
    for (const RelativePoseEdge& edge : scenario.closures) {
      if (!base.AddLoopClosure(edge).ok()) Fail("AddLoopClosure failed");
    }
  }
  const size_t tile = test::MazeSubmaps(kFlightS).size();
  const double rms_before = RmsPositionError(base, scenario.truth, tile);
  OptimizeResult result;
  double rms_after = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    PoseGraph graph = base;
    state.ResumeTiming();
    result = graph.Optimize();
    state.PauseTiming();
    if (result.termination == Termination::kFailed) Fail("Optimize failed: " + result.message);
    rms_after = RmsPositionError(graph, scenario.truth, tile);
    state.ResumeTiming();
  }
  const int32_t pre_iterations = result.pre_optimization ? result.pre_optimization->iterations : 0;
  state.counters["nodes"] = static_cast<double>(n);
  state.counters["pairs"] = result.edges.registration_pairs;
  state.counters["reg_blocks"] = result.edges.registration_blocks;
  state.counters["reg_points"] = static_cast<double>(result.edges.registration_points);
  state.counters["closures"] = result.edges.loop_closures;
  state.counters["frozen_pairs"] = result.edges.frozen_pairs;
  state.counters["iterations"] = result.iterations;
  state.counters["pre_iterations"] = pre_iterations;
  state.counters["build_s"] = result.build_time_s;
  state.counters["ceres_s"] = result.solve_time_s;
  state.counters["converged"] = result.termination == Termination::kConverged;
  state.counters["time_capped_at_4s"] =
      (result.solve_time_s -
       (result.pre_optimization ? result.pre_optimization->solve_time_s : 0.0)) > 4.0;
  state.counters["tile_rms_before_m"] = rms_before;
  state.counters["tile_rms_after_m"] = rms_after;
}

BENCHMARK(BM_Optimize)
    ->ArgNames({"submaps", "closures", "schur", "window", "points"})
    ->Args({10, 0, 0, 0, 1000})
    ->Args({10, 1, 0, 0, 1000})
    ->Args({100, 0, 0, 0, 1000})
    ->Args({100, 1, 0, 0, 1000})
    ->Args({100, 1, 1, 0, 1000})
    ->Args({500, 0, 0, 0, 1000})
    ->Args({500, 1, 0, 0, 1000})
    ->Args({500, 1, 1, 0, 1000})
    ->Args({100, 0, 0, 15, 1000})
    ->Args({100, 1, 0, 15, 1000})
    ->Args({500, 0, 0, 15, 1000})
    ->Args({500, 1, 0, 15, 1000})
    ->Args({100, 0, 0, 0, 500})
    ->Args({100, 0, 0, 0, 250})
    ->Args({100, 0, 0, 15, 500})
    ->Args({100, 1, 0, 15, 500})
    ->Args({100, 0, 0, 15, 250})
    ->Args({100, 1, 0, 15, 250})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace glocal::submaps

BENCHMARK_MAIN();
