#include "explore_node.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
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
  ExploreNode(const PlanningConfig& config, uint64_t seed, Endpoints e,
              std::unique_ptr<std::ofstream> trace)
      : config_(config),
        e_(std::move(e)),
        explorer_(config.explore, seed),
        window_(layer_, kWindowMapId),
        local_area_(layer_, kLocalAreaMapId),
        trace_(std::move(trace)) {}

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
    if (trace_) Trace(tick.time, map, out);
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
      for (const Eigen::Vector3d& x : out.exclude_O) {
        glocal_msgs::common::Vector3 w;
        w.x(x.x());
        w.y(x.y());
        w.z(x.z());
        r.exclude_O().push_back(w);
      }
      r.exclude_radius_m(out.exclude_radius_m);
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

  Status Finish() override {
    if (trace_ && !trace_->flush()) return Error{"planning: cannot write planning_trace.csv"};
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
            {"detours", s.detours},
            {"detour_expansions", s.detour_expansions},
            {"view_turns", s.view_turns},
            {"blind_paths", s.blind_paths},
            {"avoided", s.avoided},
            {"avoid_resets", s.avoid_resets},
            {"goals_given_up", s.goals_given_up},
            {"frontiers_excluded", s.frontiers_excluded},
            {"frontiers_deferred", s.frontiers_deferred},
            {"deferrals_ended", s.deferrals_ended},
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

  // One row of planning_trace.csv: what the window knew of the robot's place and of the line
  // to its target (sampled every half voxel) when the planner decided.
  void Trace(SimTime now, const LayerMapQuery& map, const ExplorerOutput& out) {
    const auto distance = [](std::optional<double> d) {
      return d ? fmt::format("{:.3f}", *d) : std::string();
    };
    const Eigen::Vector3d a = T_O_B_->position();
    const Eigen::Vector3d b = out.target_O.position();
    const double step = 0.5 * map.grid().voxel_size();
    const int samples = 1 + static_cast<int>(std::ceil((b - a).norm() / step));
    std::optional<double> line_min;
    int unobserved = 0;
    for (int i = 0; i <= samples; ++i) {
      const std::optional<double> d = map.WindowDistance(a + (b - a) * (double(i) / samples));
      if (!d) {
        ++unobserved;
      } else if (!line_min || *d < *line_min) {
        line_min = d;
      }
    }
    std::string reason = out.reason;
    std::replace(reason.begin(), reason.end(), '"', '\'');
    *trace_ << fmt::format(
        "{:.1f},{},{:.3f},{:.3f},{:.3f},{:.4f},{:.3f},{:.3f},{:.3f},{:.4f},{:d},{},{},{},{:.3f},"
        "\"{}\"\n",
        now.seconds(), ToString(out.state), a.x(), a.y(), a.z(), T_O_B_->yaw(), b.x(), b.y(), b.z(),
        out.target_O.yaw(), out.hold ? 1 : 0, distance(map.WindowDistance(a)),
        distance(map.WindowDistance(b)), distance(line_min),
        double(unobserved) / double(samples + 1), reason);
  }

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
  std::unique_ptr<std::ofstream> trace_;  // planning_trace.csv, when config.trace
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
  std::unique_ptr<std::ofstream> trace;
  if (config.trace && !context.run_dir.empty()) {
    const std::filesystem::path file = context.run_dir / "planning_trace.csv";
    trace = std::make_unique<std::ofstream>(file);
    if (!*trace) return Error{"planning: cannot create " + file.string()};
    *trace << "t_s,state,x_O,y_O,z_O,yaw,target_x_O,target_y_O,target_z_O,target_yaw,hold,"
              "window_distance_m,target_window_distance_m,line_min_window_distance_m,"
              "line_unobserved_fraction,reason\n";
  }
  return std::unique_ptr<transport::Node>(
      std::make_unique<ExploreNode>(config, context.seed, std::move(e), std::move(trace)));
}

}  // namespace glocal::planning
