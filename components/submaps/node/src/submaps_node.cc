#include "glocal/submaps/node/submaps_node.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>

#include <spdlog/spdlog.h>

#include "glocal/common/fnv.h"
#include "glocal/submaps/persistence.h"
#include "glocal/transport/convert.h"
#include "glocal/transport/publisher.h"
#include "glocal/transport/subscriber.h"
#include "glocal/transport/topics.h"
#include "glocal/voxel/export.h"
#include "glocal/voxel/wire/batch_stream.h"
#include "glocal/voxel/wire/map_mirror.h"
#include "glocal/voxel/wire/submap_receiver.h"
#include "glocal_msgs/mappingPubSubTypes.h"
#include "glocal_msgs/sensingPubSubTypes.h"
#include "glocal_msgs/submapsPubSubTypes.h"

namespace glocal::submaps {

void SubmapsConfig::Validate(ConfigErrors& e) const {
  e.Check(max_batches_per_step >= 1, "max_batches_per_step", max_batches_per_step, "must be >= 1");
  e.Check(std::isfinite(solve_latency_s) && solve_latency_s >= 0.0, "solve_latency_s",
          solve_latency_s, "must be finite and >= 0");
}

namespace {

namespace mapping = glocal_msgs::mapping;
using voxel::wire::BatchEndpoint;
using voxel::wire::BatchStream;
using TsdfType = mapping::TsdfBlockBatchPubSubType;
using ClosureType = glocal_msgs::sensing::LoopClosurePubSubType;
using PosesType = glocal_msgs::submaps::SubmapPosesPubSubType;

constexpr uint32_t kWindowMapId = 0;
constexpr uint32_t kLocalAreaMapId = 1;

// FNV-1a over every submap id and the bits of its pose: two runs with equal hashes hold the same
// poses bit for bit.
uint64_t PosesHash(const std::map<uint32_t, Pose4Dof>& poses) {
  Fnv1a h;
  for (const auto& [id, p] : poses) {
    h.Add(uint64_t{id});
    for (double d : {p.position().x(), p.position().y(), p.position().z(), p.yaw()}) h.Add(d);
  }
  return h.value();
}

double Ms(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

struct Endpoints {
  std::unique_ptr<voxel::wire::SubmapReceiver> submaps;
  std::unique_ptr<transport::LoanSubscriber<TsdfType>> window;
  std::unique_ptr<transport::Subscriber<ClosureType>> closures;
  std::unique_ptr<transport::Publisher<PosesType>> poses;
  std::unique_ptr<transport::Publisher<TsdfType>> local_area;
};

class SubmapsNode final : public transport::Node {
 public:
  SubmapsNode(const SubmapsConfig& config, std::filesystem::path run_dir, Endpoints e,
              std::unique_ptr<GlobalMap> map, std::optional<SubmapStore> store)
      : config_(config),
        run_dir_(std::move(run_dir)),
        e_(std::move(e)),
        map_(std::move(map)),
        store_(std::move(store)),
        window_(config.map.layer, kWindowMapId),
        local_area_(std::move(e_.local_area), config.max_batches_per_step) {
    if (!map_->submaps().empty()) {
      e_.submaps->SetCompletedThrough(map_->submaps().rbegin()->first);
      restored_submaps_ = map_->submaps().size();
    }
  }

  Status Step(const transport::Tick& tick) override {
    std::vector<voxel::Submap> arrived = e_.submaps->Take(tick.time);
    bool window_changed = false;
    for (const auto& b : e_.window->TakeBefore(tick.time)) {
      if (Status s = window_.Apply(*b); !s.ok()) spdlog::warn("submaps: window: {}", s.reason());
      window_changed = true;
    }

    for (voxel::Submap& s : arrived) {
      // Persisted before anything else: a crash from here on loses nothing.
      if (store_) {
        if (Status st = store_->WriteSubmap(s); !st.ok()) return st;
      }
      const auto t0 = std::chrono::steady_clock::now();
      const uint32_t id = s.id;
      if (Status st = map_->AddSubmap(std::move(s)); !st.ok()) {
        spdlog::warn("submaps: submap {} not added: {}", id, st.reason());
        continue;
      }
      add_ms_ += Ms(std::chrono::steady_clock::now() - t0);
    }
    bool closures_changed = false;
    for (const auto& c : e_.closures->TakeBefore(tick.time)) {
      closures_changed = true;
      LoopClosureInput in;
      in.stamp_a = transport::FromWire(c->stamp_a());
      in.stamp_b = transport::FromWire(c->stamp_b());
      in.T_Ba_Bb = transport::FromWire(c->T_A_B());
      in.information =
          Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(c->information().data());
      in.T_B_S = transport::FromWire(c->T_B_S());
      in.received = tick.time;
      if (std::optional<LoopClosureReport> r = map_->AddLoopClosure(in)) Note(*r);
    }
    for (const LoopClosureReport& r : map_->TakeDecidedClosures(tick.time)) {
      closures_changed = true;
      Note(r);
    }
    // Accepted and waiting closures are persisted with the pose graph: place recognition does
    // not send them again.
    if (store_ && closures_changed) {
      if (Status s = store_->WritePoseGraph(map_->State()); !s.ok()) return s;
    }

    if (map_->solving() && tick.time >= solve_due_) {
      if (Status s = FinishSolve(); !s.ok()) return s;
    }
    if (!map_->solving() && map_->needs_optimization()) {
      map_->StartOptimization();
      solve_due_ = tick.time + SimTime::FromSeconds(config_.solve_latency_s);
    }
    if (map_->pose_version() != published_version_ && !map_->poses().empty()) {
      if (Status s = PublishPoses(tick.time); !s.ok()) return s;
    }

    // The local area follows the window; its content is read when its batches are sent, so it
    // changes only between complete updates.
    if (local_area_.idle() && (window_changed || local_area_version_ != map_->pose_version()) &&
        window_.tsdf().num_blocks() > 0) {
      const auto t0 = std::chrono::steady_clock::now();
      Result<LocalAreaUpdate> u = map_->UpdateLocalArea(window_.tsdf().SortedBlocks());
      local_area_ms_ += Ms(std::chrono::steady_clock::now() - t0);
      if (!u.ok()) return Error{"local area: " + u.reason()};
      local_area_version_ = map_->pose_version();
      local_area_.Plan(map_->local_area().layer(), std::move(u->changed_blocks),
                       std::move(u->removed_blocks), kLocalAreaMapId);
    }
    return local_area_.Send(map_->local_area().layer(), tick.time,
                            glocal_msgs::common::FRAME_ODOMETRY, local_area_version_);
  }

  // The global map at its final poses, merged, for people to look at.
  Status Finish() override {
    if (map_->solving()) {
      if (Status s = FinishSolve(); !s.ok()) return s;
    }
    if (run_dir_.empty() || map_->submaps().empty()) return Status::Ok();
    const std::filesystem::path dir = run_dir_ / "maps";
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return Error{"cannot create " + dir.string() + ": " + ec.message()};
    LocalArea merged(config_.map.layer, config_.map.local_area);
    std::vector<voxel::BlockIndex> everywhere;
    for (const auto& [id, s] : map_->submaps()) {
      for (const auto& [b, bits] : s.observed) {
        const Eigen::Vector3d c =
            map_->poses().at(id) * s.grid().Center(s.grid().GlobalOf(b, {8, 8, 8}));
        everywhere.push_back(s.grid().BlockOf(s.grid().VoxelOf(c)));
      }
    }
    std::sort(everywhere.begin(), everywhere.end(), voxel::IndexLess);
    everywhere.erase(std::unique(everywhere.begin(), everywhere.end()), everywhere.end());
    Result<LocalAreaUpdate> u =
        merged.Update(everywhere, map_->poses(), map_->submaps(), map_->spatial_index());
    if (!u.ok()) return Error{"final map: " + u.reason()};
    return voxel::WriteMeshPly(merged.layer(), voxel::MeshConfig{}, dir / "global_mesh.ply");
  }

  nlohmann::json Summary() const override {
    return {{"map", map_->stats().ToJson()},
            {"submaps", map_->submaps().size()},
            {"restored_submaps", restored_submaps_},
            {"assembler", e_.submaps->stats().ToJson()},
            {"blocks_overwritten", e_.submaps->overwritten()},
            {"pose_version", map_->pose_version()},
            {"poses_hash", PosesHash(map_->poses())},
            {"poses_published", poses_published_},
            {"loop_closures", closures_},
            {"registration_pairs", map_->pose_graph().num_registration_pairs()},
            {"add_submap_ms", add_ms_},
            {"optimize_ms", optimize_ms_},
            {"max_optimize_ms", max_optimize_ms_},
            {"solve_wait_ms", solve_wait_ms_},
            {"max_solve_wait_ms", max_solve_wait_ms_},
            {"frozen_pairs", frozen_pairs_},
            {"solver_iterations", solver_iterations_},
            {"registration_points", registration_points_},
            {"last_termination", last_termination_},
            {"local_area_ms", local_area_ms_},
            {"local_area_blocks", map_->local_area().layer().num_blocks()},
            {"local_area_stream", local_area_.Summary()}};
  }

 private:
  // Waits for the running solve (the step's only wait on it), applies it and persists the graph.
  Status FinishSolve() {
    const auto t0 = std::chrono::steady_clock::now();
    const OptimizeResult result = map_->FinishOptimization();
    const double wait_ms = Ms(std::chrono::steady_clock::now() - t0);
    solve_wait_ms_ += wait_ms;
    max_solve_wait_ms_ = std::max(max_solve_wait_ms_, wait_ms);
    optimize_ms_ += result.solve_time_s * 1e3;
    max_optimize_ms_ = std::max(max_optimize_ms_, result.solve_time_s * 1e3);
    frozen_pairs_ = result.edges.frozen_pairs;
    solver_iterations_ += result.iterations;
    registration_points_ += result.edges.registration_points;
    last_termination_ = std::string(ToString(result.termination));
    if (result.termination == Termination::kTimeCap) {
      spdlog::warn(
          "submaps: a pose-graph solve hit the {} s time cap (the map now depends on the "
          "machine's speed)",
          config_.map.pose_graph.solver.max_time_s);
    }
    if (store_) return store_->WritePoseGraph(map_->State());
    return Status::Ok();
  }

  // Logs a decided closure.
  void Note(const LoopClosureReport& r) {
    nlohmann::json j = {{"stamp_a_s", r.stamp_a.seconds()},
                        {"stamp_b_s", r.stamp_b.seconds()},
                        {"accepted", r.accepted()}};
    if (r.id_a) j["id_a"] = *r.id_a;
    if (r.id_b) j["id_b"] = *r.id_b;
    if (r.refined) {
      j["correction_m"] = r.refined->correction.position_m;
      j["correction_deg"] = r.refined->correction.yaw_rad * 180.0 / M_PI;
      j["overlap"] = r.refined->overlap_fraction;
      j["rms_m"] = r.refined->rms_m;
    }
    if (!r.accepted()) j["reason"] = r.error;
    spdlog::info("submaps: loop closure {:.1f} s -> {:.1f} s {}", r.stamp_a.seconds(),
                 r.stamp_b.seconds(), r.accepted() ? "accepted" : "rejected: " + r.error);
    closures_.push_back(std::move(j));
  }

  Status PublishPoses(SimTime stamp) {
    glocal_msgs::submaps::SubmapPoses m;
    m.header().stamp(transport::ToWire(stamp));
    m.header().frame(glocal_msgs::common::FRAME_ODOMETRY);
    m.header().seq(poses_published_);
    m.version(map_->pose_version());
    for (const auto& [id, pose] : map_->poses()) {
      glocal_msgs::submaps::SubmapPose p;
      p.submap_id(id);
      p.T_O_M(transport::ToWire(pose));
      m.poses().push_back(p);
    }
    if (Status s = e_.poses->Write(m); !s.ok()) return s;
    published_version_ = map_->pose_version();
    ++poses_published_;
    return Status::Ok();
  }

  SubmapsConfig config_;
  std::filesystem::path run_dir_;
  Endpoints e_;
  std::unique_ptr<GlobalMap> map_;
  std::optional<SubmapStore> store_;
  voxel::wire::MapMirror window_;
  BatchStream<TsdfType, voxel::TsdfLayer> local_area_;
  uint64_t local_area_version_ = 0;
  uint64_t published_version_ = 0;
  uint64_t poses_published_ = 0;
  size_t restored_submaps_ = 0;
  nlohmann::json closures_ = nlohmann::json::array();
  SimTime solve_due_;
  int32_t frozen_pairs_ = 0;
  double add_ms_ = 0.0, optimize_ms_ = 0.0, max_optimize_ms_ = 0.0, local_area_ms_ = 0.0;
  double solve_wait_ms_ = 0.0, max_solve_wait_ms_ = 0.0;
  // Summed over solves: Levenberg-Marquardt iterations, registration points (the cost of a
  // solve is about their product).
  int64_t solver_iterations_ = 0, registration_points_ = 0;
  std::string last_termination_;
};

}  // namespace

Result<std::unique_ptr<transport::Node>> MakeSubmapsNode(const SubmapsConfig& given,
                                                         transport::NodeContext& context) {
  // A lockstep clock waits for the solve, so it ends on iterations and tolerances alone: a
  // wall-time cap would make the map, and the whole run after it, depend on the machine's load.
  SubmapsConfig config = given;
  if (context.lockstep) {
    config.map.pose_graph.solver.max_time_s = 1e9;  // Ceres' own default: no cap
  }
  if (config.map.layer.voxels_per_side != static_cast<int32_t>(mapping::kVoxelsPerSide)) {
    return Error{"map.layer.voxels_per_side " + std::to_string(config.map.layer.voxels_per_side) +
                 ": the block batches on the wire hold blocks of " +
                 std::to_string(mapping::kVoxelsPerSide) + " voxels per side"};
  }
  // Resume from what a previous run of this process persisted.
  std::optional<SubmapStore> store;
  std::unique_ptr<GlobalMap> map;
  if (config.persist && !context.run_dir.empty()) {
    Result<SubmapStore> opened = SubmapStore::Open(StoreDir(context.run_dir));
    if (!opened.ok()) return Error{opened.reason()};
    Result<std::vector<voxel::Submap>> submaps = opened->LoadSubmaps();
    if (!submaps.ok()) return Error{"cannot resume: " + submaps.reason()};
    Result<std::optional<PoseGraphState>> state = opened->LoadPoseGraph();
    if (!state.ok()) return Error{"cannot resume: " + state.reason()};
    if (!submaps->empty()) {
      spdlog::info("submaps: resuming from {} persisted submaps", submaps->size());
      Result<std::unique_ptr<GlobalMap>> restored =
          GlobalMap::Restore(config.map, std::move(submaps).value(), *state);
      if (!restored.ok()) return Error{"cannot resume: " + restored.reason()};
      map = std::move(restored).value();
    }
    store = std::move(opened).value();
  }
  if (!map) map = std::make_unique<GlobalMap>(config.map);

  Endpoints e;
  auto submaps =
      voxel::wire::SubmapReceiver::Create(context.participant, config.map.layer, "submaps");
  if (!submaps.ok()) return Error{submaps.reason()};
  e.submaps = std::move(submaps).value();
  // The window's blocks as copies too (see SubmapReceiver: this process is the one restarted).
  auto window = voxel::wire::SubscribeBatchCopies(context.participant, topics::kWindowTsdf);
  if (!window.ok()) return Error{window.reason()};
  e.window = std::move(window).value();
  transport::SubscriberOptions<ClosureType> closure_options;
  closure_options.queue_capacity = 16;
  auto closures = transport::Subscriber<ClosureType>::Create(context.participant,
                                                             topics::kLoopClosure, closure_options);
  if (!closures.ok()) return Error{closures.reason()};
  e.closures = std::move(closures).value();
  transport::EndpointOptions pose_options;
  pose_options.profile = "glocal_state";
  pose_options.depth = 1;
  auto poses = transport::Publisher<PosesType>::Create(context.participant, topics::kSubmapPoses,
                                                       pose_options);
  if (!poses.ok()) return Error{poses.reason()};
  e.poses = std::move(poses).value();
  auto local_area = transport::Publisher<TsdfType>::Create(
      context.participant, topics::kLocalAreaTsdf, BatchEndpoint(config.max_batches_per_step));
  if (!local_area.ok()) return Error{local_area.reason()};
  e.local_area = std::move(local_area).value();
  return std::unique_ptr<transport::Node>(std::make_unique<SubmapsNode>(
      config, context.run_dir, std::move(e), std::move(map), std::move(store)));
}

}  // namespace glocal::submaps
