#include "glocal/submaps/global_map.h"

#include <algorithm>
#include <chrono>
#include <set>
#include <utility>

namespace glocal::submaps {

namespace {

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Eigen::AlignedBox3d BoundsInO(const ProcessedSubmap& s, const Pose4Dof& T_O_M) {
  Eigen::AlignedBox3d out;
  if (s.observed_bounds_M.isEmpty()) return out;
  const Eigen::AlignedBox3d b = s.observed_bounds_M.cast<double>();
  for (int c = 0; c < 8; ++c)
    out.extend(T_O_M * b.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)));
  return out;
}

}  // namespace

void GlobalMapConfig::Validate(ConfigErrors& e) const {
  e.Check(std::isfinite(loop_closure_wait_s) && loop_closure_wait_s >= 0.0, "loop_closure_wait_s",
          loop_closure_wait_s, "must be finite and >= 0");
}

nlohmann::json GlobalMapStats::ToJson() const {
  return {{"submaps", submaps},
          {"loop_closures_received", loop_closures_received},
          {"loop_closures_accepted", loop_closures_accepted},
          {"loop_closures_rejected", loop_closures_rejected},
          {"loop_closures_expired", loop_closures_expired},
          {"optimizations", optimizations},
          {"rehashed", rehashed},
          {"processing_s", processing_s},
          {"optimization_s", optimization_s},
          {"adopt_s", adopt_s},
          {"local_area_s", local_area_s}};
}

GlobalMap::GlobalMap(const GlobalMapConfig& config)
    : config_(config),
      index_(config.spatial_index),
      graph_(config.pose_graph),
      local_area_(config.layer, config.local_area) {
  const ConfigErrors errors = ValidateConfig(config_, "global_map");
  if (!errors.ok()) Die("invalid GlobalMapConfig:\n" + errors.ToString());
}

GlobalMap::~GlobalMap() {
  if (solve_.valid()) solve_.wait();
}

Result<std::unique_ptr<GlobalMap>> GlobalMap::Restore(const GlobalMapConfig& config,
                                                      std::vector<voxel::Submap> submaps,
                                                      const std::optional<PoseGraphState>& state) {
  auto map = std::make_unique<GlobalMap>(config);
  std::sort(submaps.begin(), submaps.end(),
            [](const voxel::Submap& a, const voxel::Submap& b) { return a.id < b.id; });
  if (!state) {
    // Submaps persisted before the first pose-graph write: rebuilt as if they had just arrived.
    for (voxel::Submap& s : submaps) {
      if (Status st = map->AddSubmap(std::move(s)); !st.ok()) return Error{st.reason()};
    }
    return map;
  }
  std::set<uint32_t> in_graph;
  for (const PoseGraphState::Node& n : state->nodes) in_graph.insert(n.id);
  std::map<uint32_t, const ProcessedSubmap*> by_id;
  std::vector<voxel::Submap> newer;
  for (voxel::Submap& s : submaps) {
    const uint32_t id = s.id;
    if (!in_graph.contains(id)) {
      newer.push_back(std::move(s));
      continue;
    }
    auto [it, inserted] = map->submaps_.emplace(id, ProcessSubmap(std::move(s), config.processing));
    if (!inserted) return Error{"submap " + std::to_string(id) + " is persisted twice"};
    by_id[id] = &it->second;
  }
  Result<PoseGraph> graph = PoseGraph::Restore(config.pose_graph, *state, by_id);
  if (!graph.ok()) return Error{"pose graph: " + graph.reason()};
  map->graph_ = std::move(graph).value();
  map->stats_.submaps = map->submaps_.size();
  map->SetPoses(map->graph_.PosesInOdometry());
  if (Status st = map->UpdateRegistrationPairs(); !st.ok()) return Error{st.reason()};
  map->waiting_.assign(state->waiting_closures.begin(), state->waiting_closures.end());
  map->changed_ = state->nodes_optimized < state->nodes.size() ||
                  state->loop_closures_optimized < state->loop_closures.size();
  // Submaps persisted after the pose graph was written (the process stopped between the two)
  // arrive again as they did: chained on the graph, and the closures waiting for them are tried.
  for (voxel::Submap& s : newer) {
    if (Status st = map->AddSubmap(std::move(s)); !st.ok()) return Error{st.reason()};
  }
  return map;
}

Status GlobalMap::AddSubmap(voxel::Submap submap) {
  const auto t0 = std::chrono::steady_clock::now();
  ProcessedSubmap processed = ProcessSubmap(std::move(submap), config_.processing);
  stats_.processing_s += SecondsSince(t0);
  return AddProcessedSubmap(std::move(processed));
}

Status GlobalMap::AddProcessedSubmap(ProcessedSubmap submap) {
  const uint32_t id = submap.id();
  if (!submaps_.empty() && id <= submaps_.rbegin()->first) {
    return Error{"submap " + std::to_string(id) + " does not follow submap " +
                 std::to_string(submaps_.rbegin()->first)};
  }
  if (submap.grid().voxel_size() != config_.layer.voxel_size_m ||
      submap.submap.tsdf.config().voxels_per_side != config_.layer.voxels_per_side) {
    return Error{"submap " + std::to_string(id) + " has another voxel grid than the global map"};
  }
  auto [it, inserted] = submaps_.emplace(id, std::move(submap));
  if (Status s = graph_.AddSubmap(it->second); !s.ok()) {
    submaps_.erase(it);
    return s;
  }
  ++stats_.submaps;
  changed_ = true;
  SetPoses(graph_.PosesInOdometry());
  if (Status s = UpdateRegistrationPairs(); !s.ok()) return s;
  // Closures that were waiting for this submap.
  std::deque<LoopClosureInput> waiting;
  waiting.swap(waiting_);
  for (const LoopClosureInput& c : waiting) {
    if (std::optional<LoopClosureReport> r = TryLoopClosure(c)) decided_.push_back(std::move(*r));
  }
  return Status::Ok();
}

void GlobalMap::SetPoses(std::map<uint32_t, Pose4Dof> poses) {
  for (const auto& [id, pose] : poses) {
    auto old = poses_.find(id);
    const ProcessedSubmap& s = submaps_.at(id);
    if (old == poses_.end()) {
      index_.Insert(id, pose, s.grid(), s.ObservedBlocks());
    } else if (!old->second.IsApprox(pose, 0.0)) {
      // Any move re-indexes: the cells are exact bounds, and re-hashing costs O(blocks).
      index_.Update(id, pose, s.grid(), s.ObservedBlocks());
      ++stats_.rehashed;
    }
  }
  poses_ = std::move(poses);
}

Status GlobalMap::UpdateRegistrationPairs() {
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  for (const auto& [id, s] : submaps_) {
    const Eigen::AlignedBox3d box = BoundsInO(s, poses_.at(id));
    for (uint32_t other : index_.OverlapCandidates(id)) {
      if (other <= id) continue;
      const Eigen::AlignedBox3d other_box = BoundsInO(submaps_.at(other), poses_.at(other));
      if (box.intersects(other_box)) pairs.emplace_back(id, other);
    }
  }
  return graph_.SetRegistrationPairs(std::move(pairs));
}

std::optional<LoopClosureReport> GlobalMap::AddLoopClosure(const LoopClosureInput& closure) {
  ++stats_.loop_closures_received;
  return TryLoopClosure(closure);
}

std::optional<LoopClosureReport> GlobalMap::TryLoopClosure(const LoopClosureInput& c) {
  const SimTime newer = std::max(c.stamp_a, c.stamp_b);
  if (submaps_.empty() || newer > submaps_.rbegin()->second.submap.end) {
    waiting_.push_back(c);
    return std::nullopt;
  }
  LoopClosureReport report;
  report.stamp_a = c.stamp_a;
  report.stamp_b = c.stamp_b;
  const auto reject = [&](std::string why) {
    report.error = std::move(why);
    ++stats_.loop_closures_rejected;
    return report;
  };
  Result<RelativePoseEdge> edge =
      MapToSubmaps(c.stamp_a, c.stamp_b, c.T_Ba_Bb, c.information, c.T_B_S, submaps_);
  if (!edge.ok()) return reject(edge.reason());
  report.id_a = edge->id_a;
  report.id_b = edge->id_b;
  report.T_a_b_measured = edge->T_a_b;
  Result<RefinedClosure> refined = RefineWithGicp(submaps_.at(edge->id_a), submaps_.at(edge->id_b),
                                                  edge->T_a_b, config_.loop_closure);
  if (!refined.ok()) return reject("GICP: " + refined.reason());
  report.refined = *refined;
  RelativePoseEdge verified = *edge;
  verified.T_a_b = refined->T_a_b;
  const std::map<uint32_t, Pose4Dof> estimates = graph_.Estimates();
  if (Status s =
          CheckConsistency(verified, estimates.at(verified.id_a), estimates.at(verified.id_b),
                           PathLengthM(verified.id_a, verified.id_b), config_.loop_closure);
      !s.ok()) {
    return reject("inconsistent with the map: " + s.reason());
  }
  if (Status s = graph_.AddLoopClosure(verified); !s.ok()) return reject(s.reason());
  ++stats_.loop_closures_accepted;
  changed_ = true;
  return report;
}

std::vector<LoopClosureReport> GlobalMap::TakeDecidedClosures(SimTime now) {
  const SimTime wait = SimTime::FromSeconds(config_.loop_closure_wait_s);
  std::deque<LoopClosureInput> keep;
  for (const LoopClosureInput& c : waiting_) {
    if (now - c.received <= wait) {
      keep.push_back(c);
      continue;
    }
    ++stats_.loop_closures_expired;
    LoopClosureReport report;
    report.stamp_a = c.stamp_a;
    report.stamp_b = c.stamp_b;
    report.error = "no submap covered its stamps within loop_closure_wait_s";
    decided_.push_back(std::move(report));
  }
  waiting_.swap(keep);
  std::vector<LoopClosureReport> out;
  out.swap(decided_);
  return out;
}

double GlobalMap::PathLengthM(uint32_t id_a, uint32_t id_b) const {
  // The sensor's path from the middle scan of the older submap to that of the newer one, over
  // the scans of the submaps between (consecutive submaps share scans: each stamp counts once).
  const uint32_t lo = std::min(id_a, id_b), hi = std::max(id_a, id_b);
  const SimTime from = submaps_.at(lo).middle_stamp(), to = submaps_.at(hi).middle_stamp();
  std::map<SimTime, Vector3> path;
  for (auto it = submaps_.lower_bound(lo); it != submaps_.end() && it->first <= hi; ++it) {
    const voxel::Submap& s = it->second.submap;
    for (size_t k = 0; k < s.T_O_S.size(); ++k) {
      if (s.scan_stamps[k] >= from && s.scan_stamps[k] <= to) {
        path.emplace(s.scan_stamps[k], s.T_O_S[k].translation());
      }
    }
  }
  double length = 0.0;
  for (auto it = path.begin(); it != path.end() && std::next(it) != path.end(); ++it) {
    length += (std::next(it)->second - it->second).norm();
  }
  return length;
}

OptimizeResult GlobalMap::Optimize() {
  StartOptimization();
  return FinishOptimization();
}

void GlobalMap::StartOptimization() {
  if (solve_.valid()) Die("GlobalMap::StartOptimization: a solve is running");
  changed_ = false;
  // The copy points at the same ProcessedSubmaps, which nothing changes once added (std::map
  // insertions leave them in place), so the worker reads them while the owner adds new ones.
  solve_ = std::async(std::launch::async, [graph = graph_]() mutable {
    const auto t0 = std::chrono::steady_clock::now();
    OptimizeResult result = graph.Optimize();
    return Solved{
        .graph = std::move(graph), .result = std::move(result), .wall_s = SecondsSince(t0)};
  });
}

OptimizeResult GlobalMap::FinishOptimization() {
  if (!solve_.valid()) Die("GlobalMap::FinishOptimization: no solve is running");
  const auto t0 = std::chrono::steady_clock::now();
  Solved solved = solve_.get();
  OptimizeResult result = std::move(solved.result);
  ++stats_.optimizations;
  stats_.optimization_s += solved.wall_s;
  if (result.termination == Termination::kFailed) return result;
  if (Status s = graph_.Adopt(solved.graph); !s.ok()) Die("adopting a solve: " + s.reason());
  result.version = graph_.version();
  SetPoses(graph_.PosesInOdometry());
  if (Status s = UpdateRegistrationPairs(); !s.ok()) {
    Die("registration pairs after an optimization: " + s.reason());
  }
  stats_.adopt_s += SecondsSince(t0);
  return result;
}

Result<LocalAreaUpdate> GlobalMap::UpdateLocalArea(
    std::span<const voxel::BlockIndex> window_blocks_O) {
  const auto t0 = std::chrono::steady_clock::now();
  Result<LocalAreaUpdate> update = local_area_.Update(window_blocks_O, poses_, submaps_, index_);
  stats_.local_area_s += SecondsSince(t0);
  return update;
}

PoseGraphState GlobalMap::State() const {
  PoseGraphState state = graph_.State();
  state.waiting_closures.assign(waiting_.begin(), waiting_.end());
  return state;
}

SubmapQuery GlobalMap::DirectQuery() const {
  SubmapQueryConfig config;
  config.occupied_distance_m = config_.local_area.occupied_distance_m;
  return SubmapQuery(config_.layer, config, index_, poses_, LookupIn(submaps_));
}

}  // namespace glocal::submaps
