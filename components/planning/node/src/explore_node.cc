#include "explore_node.h"

#include <algorithm>
#include <chrono>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "glocal/planning/layer_map_query.h"
#include "glocal/transport/convert.h"
#include "glocal/transport/publisher.h"
#include "glocal/transport/submap_poses.h"
#include "glocal/transport/subscriber.h"
#include "glocal/transport/topics.h"
#include "glocal/voxel/esdf.h"
#include "glocal/voxel/wire/map_mirror.h"
#include "glocal/voxel/wire/submap_receiver.h"
#include "glocal_msgs/frontiersPubSubTypes.h"
#include "glocal_msgs/mappingPubSubTypes.h"
#include "glocal_msgs/planningPubSubTypes.h"
#include "glocal_msgs/submapsPubSubTypes.h"
#include "ros/nav_msgsPubSubTypes.h"

namespace glocal::planning {

namespace {

namespace msg = glocal_msgs::planning;
namespace frontier_msgs = glocal_msgs::frontiers;
using OdometryType = nav_msgs::msg::dds_::Odometry_PubSubType;
using TsdfType = glocal_msgs::mapping::TsdfBlockBatchPubSubType;
using EsdfType = glocal_msgs::mapping::EsdfBlockBatchPubSubType;
using RequestType = frontier_msgs::GlobalPathRequestPubSubType;
using ResponseType = frontier_msgs::GlobalPathResponsePubSubType;

// The map ids of the block streams (the sliding window's and the global map's nodes).
constexpr uint32_t kWindowMapId = 0;
constexpr uint32_t kLocalAreaMapId = 1;

double Ms(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

PathAnswer FromWire(const frontier_msgs::GlobalPathResponse& r) {
  PathAnswer a;
  a.request_id = r.request_id();
  a.reason = r.reason();
  switch (r.status()) {
    case frontier_msgs::PATH_FOUND:
      a.status = PathAnswer::Status::kFound;
      break;
    case frontier_msgs::PATH_NO_FRONTIER_LEFT:
      a.status = PathAnswer::Status::kNoFrontierLeft;
      break;
    case frontier_msgs::PATH_UNREACHABLE:
      a.status = PathAnswer::Status::kUnreachable;
      break;
    case frontier_msgs::PATH_NO_START:
      a.status = PathAnswer::Status::kNoStart;
      break;
    default:
      a.status = PathAnswer::Status::kRejected;
      break;
  }
  for (const auto& w : r.waypoints()) {
    a.waypoints.push_back({w.submap_id(), Eigen::Vector3d(w.position_M().x(), w.position_M().y(),
                                                          w.position_M().z())});
  }
  return a;
}

uint8_t ToWire(ExplorerState state) {
  switch (state) {
    case ExplorerState::kLocal:
      return msg::STATE_LOCAL;
    case ExplorerState::kAwaitingPath:
    case ExplorerState::kGlobal:
    case ExplorerState::kBacktracking:
      return msg::STATE_GLOBAL;
    case ExplorerState::kFinished:
      return msg::STATE_FINISHED;
  }
  return msg::STATE_FAILED;
}

Status ValidResponse(const frontier_msgs::GlobalPathResponse& r) {
  for (const auto& w : r.waypoints()) {
    const auto& p = w.position_M();
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z())) {
      return Error{"path response " + std::to_string(r.request_id()) +
                   " has a non-finite waypoint"};
    }
  }
  return Status::Ok();
}

struct Endpoints {
  std::unique_ptr<transport::Subscriber<OdometryType>> odometry;
  std::unique_ptr<transport::LoanSubscriber<EsdfType>> window;
  std::unique_ptr<transport::LoanSubscriber<TsdfType>> local_area;
  std::unique_ptr<transport::SubmapPosesReader> poses;
  std::unique_ptr<transport::Subscriber<ResponseType>> responses;
  std::unique_ptr<transport::Publisher<RequestType>> requests;
  std::unique_ptr<transport::Publisher<msg::CommandPubSubType>> command;
  std::unique_ptr<transport::Publisher<msg::StatusPubSubType>> status;
};

class ExploreNode final : public transport::Node {
 public:
  ExploreNode(const PlanningConfig& config, uint64_t seed, Endpoints e)
      : config_(config),
        e_(std::move(e)),
        explorer_(config.explore, seed),
        window_(layer_, kWindowMapId),
        local_area_(layer_, kLocalAreaMapId) {}

  Status Step(const transport::Tick& tick) override {
    for (auto& o : e_.odometry->TakeBefore(tick.time)) {
      T_O_B_ = Pose4Dof::FromTransform(transport::FromWire(o->pose().pose()));
    }
    for (const auto& b : e_.window->TakeBefore(tick.time)) {
      if (!b.valid()) {
        ++overwritten_;
        continue;
      }
      if (Status s = window_.Apply(*b); !s.ok()) spdlog::warn("planning: window: {}", s.reason());
    }
    for (const auto& b : e_.local_area->TakeBefore(tick.time)) {
      if (!b.valid()) {
        ++overwritten_;
        continue;
      }
      if (Status s = local_area_.Apply(*b); !s.ok()) {
        spdlog::warn("planning: local area: {}", s.reason());
      }
    }
    for (const auto& m : e_.poses->TakeBefore(tick.time))
      submap_poses_ = transport::PosesFromWire(*m);
    ExplorerInput input;
    for (const auto& r : e_.responses->TakeBefore(tick.time)) input.answers.push_back(FromWire(*r));
    if (!T_O_B_) return Status::Ok();  // tick 0: nothing measured yet

    const auto t0 = std::chrono::steady_clock::now();
    const voxel::wire::TsdfWireLayer& local_area = local_area_.tsdf();
    LayerMapQuery map(window_.esdf(), [&](const voxel::VoxelIndex& v) {
      const voxel::wire::TsdfWireVoxel* voxel = local_area.FindVoxel(v);
      if (voxel == nullptr || !voxel->observed()) return voxel::VoxelState::kUnknown;
      return voxel->distance_m <= kOccupiedDistance ? voxel::VoxelState::kOccupied
                                                    : voxel::VoxelState::kFree;
    });
    map.SetClearingSphere(T_O_B_->position(), config_.explore.clearing_radius_m);
    input.now = tick.time;
    input.T_O_B = *T_O_B_;
    input.submap_poses = &submap_poses_;
    const ExplorerState before = explorer_.state();
    const ExplorerOutput out = explorer_.Step(input, map);
    const double ms = Ms(std::chrono::steady_clock::now() - t0);
    step_ms_ += ms;
    max_step_ms_ = std::max(max_step_ms_, ms);
    if (out.state != before || out.reason != last_reason_) {
      spdlog::info("explore t = {:.1f} s: {} ({})", tick.time.seconds(), ToString(out.state),
                   out.reason);
      last_reason_ = out.reason;
    }

    if (out.request_id) {
      frontier_msgs::GlobalPathRequest r;
      r.header().stamp(transport::ToWire(tick.time));
      r.header().frame(glocal_msgs::common::FRAME_ODOMETRY);
      r.header().seq(*out.request_id);
      r.request_id(*out.request_id);
      r.start_O().x(T_O_B_->position().x());
      r.start_O().y(T_O_B_->position().y());
      r.start_O().z(T_O_B_->position().z());
      r.to_closest_frontier(true);
      for (const Eigen::Vector3d& a : out.avoid_O) {
        glocal_msgs::common::Vector3 w;
        w.x(a.x());
        w.y(a.y());
        w.z(a.z());
        r.avoid_O().push_back(w);
      }
      if (Status s = e_.requests->Write(r); !s.ok()) return s;
    }
    msg::Command command;
    command.header().stamp(transport::ToWire(tick.time));
    command.header().frame(glocal_msgs::common::FRAME_ODOMETRY);
    command.header().seq(seq_);
    command.target_O(transport::ToWire(out.target_O));
    command.max_speed_mps(out.max_speed_mps);
    command.hold(out.hold);
    if (Status s = e_.command->Write(command); !s.ok()) return s;

    msg::Status status;
    status.header() = command.header();
    status.state(ToWire(out.state));
    status.reason(out.reason);
    status.local_plans(explorer_.stats().local_targets);
    status.global_plans(explorer_.stats().paths_found);
    if (Status s = e_.status->Write(status); !s.ok()) return s;
    ++seq_;
    return Status::Ok();
  }

  std::string EndRunRequest() const override {
    if (!config_.end_run_when_done) return "";
    if (explorer_.state() != ExplorerState::kFinished) return "";
    return explorer_.complete() ? "exploration finished: no frontier left"
                                : "exploration finished: no reachable frontier left";
  }

  nlohmann::json Summary() const override {
    const ExplorerStats& s = explorer_.stats();
    const LocalPlannerStats& l = explorer_.local_planner().stats();
    return {{"planner", config_.planner},
            {"state", ToString(explorer_.state())},
            {"finished", explorer_.state() == ExplorerState::kFinished},
            {"complete", explorer_.complete()},
            {"commands", seq_},
            {"local_targets", s.local_targets},
            {"path_requests", s.path_requests},
            {"paths_found", s.paths_found},
            {"paths_unreachable", s.paths_unreachable},
            {"replans", s.replans},
            {"backtracks", s.backtracks},
            {"guard_stops", s.guard_stops},
            {"handovers", s.handovers},
            {"waypoint_repairs", s.waypoint_repairs},
            {"squeezed_steps", s.squeezed_steps},
            {"view_turns", s.view_turns},
            {"blind_paths", s.blind_paths},
            {"avoided", s.avoided},
            {"gain_evaluations", s.gain_evaluations},
            {"samples_drawn", l.samples_drawn},
            {"samples_accepted", l.samples_accepted},
            {"blocks_overwritten", overwritten_},
            {"step_ms", step_ms_},
            {"max_step_ms", max_step_ms_}};
  }

 private:
  // Local-area voxels observed at or below this TSDF distance are occupied (the window ESDF's
  // default threshold, so both maps classify alike).
  static constexpr float kOccupiedDistance = 0.1f;

  PlanningConfig config_;
  Endpoints e_;
  Explorer explorer_;
  voxel::LayerConfig layer_;
  voxel::wire::MapMirror window_;
  voxel::wire::MapMirror local_area_;
  std::map<uint32_t, Pose4Dof> submap_poses_;
  std::optional<Pose4Dof> T_O_B_;
  std::string last_reason_;
  uint64_t seq_ = 0, overwritten_ = 0;
  double step_ms_ = 0.0, max_step_ms_ = 0.0;
};

}  // namespace

Result<std::unique_ptr<transport::Node>> MakeExploreNode(const PlanningConfig& config,
                                                         transport::NodeContext& context) {
  Endpoints e;
  transport::SubscriberOptions<OdometryType> odometry_options;
  odometry_options.queue_capacity = 8;
  auto odometry = transport::Subscriber<OdometryType>::Create(context.participant,
                                                              topics::kOdometry, odometry_options);
  if (!odometry.ok()) return Error{odometry.reason()};
  e.odometry = std::move(odometry).value();
  auto window =
      voxel::wire::SubscribeBatchCopies<EsdfType>(context.participant, topics::kWindowEsdf);
  if (!window.ok()) return Error{window.reason()};
  e.window = std::move(window).value();
  auto local_area = voxel::wire::SubscribeBatchCopies(context.participant, topics::kLocalAreaTsdf);
  if (!local_area.ok()) return Error{local_area.reason()};
  e.local_area = std::move(local_area).value();
  auto poses = transport::SubscribeSubmapPoses(context.participant);
  if (!poses.ok()) return Error{poses.reason()};
  e.poses = std::move(poses).value();
  transport::SubscriberOptions<ResponseType> response_options;
  response_options.endpoint.profile = "glocal_stream_copy";
  response_options.endpoint.depth = 16;
  response_options.validate = ValidResponse;
  auto responses = transport::Subscriber<ResponseType>::Create(
      context.participant, topics::kGlobalPathResponse, response_options);
  if (!responses.ok()) return Error{responses.reason()};
  e.responses = std::move(responses).value();
  transport::EndpointOptions request_options;
  request_options.profile = "glocal_stream_copy";
  request_options.depth = 16;
  auto requests = transport::Publisher<RequestType>::Create(
      context.participant, topics::kGlobalPathRequest, request_options);
  if (!requests.ok()) return Error{requests.reason()};
  e.requests = std::move(requests).value();
  auto command = transport::Publisher<msg::CommandPubSubType>::Create(
      context.participant, topics::kCommand, transport::EndpointOptions{});
  if (!command.ok()) return Error{command.reason()};
  e.command = std::move(command).value();
  auto status = transport::Publisher<msg::StatusPubSubType>::Create(
      context.participant, topics::kPlannerStatus, transport::EndpointOptions{});
  if (!status.ok()) return Error{status.reason()};
  e.status = std::move(status).value();
  return std::unique_ptr<transport::Node>(
      std::make_unique<ExploreNode>(config, context.seed, std::move(e)));
}

}  // namespace glocal::planning
