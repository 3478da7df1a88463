#include "glocal/planning/node/planning_node.h"

#include "explore_node.h"

#include <optional>

#include <spdlog/spdlog.h>

#include "glocal/transport/convert.h"
#include "glocal/transport/publisher.h"
#include "glocal/transport/subscriber.h"
#include "glocal/transport/topics.h"
#include "glocal_msgs/planningPubSubTypes.h"
#include "ros/nav_msgsPubSubTypes.h"

namespace glocal::planning {

namespace {

namespace msg = glocal_msgs::planning;
using OdometryType = nav_msgs::msg::dds_::Odometry_PubSubType;
using PathType = nav_msgs::msg::dds_::Path_PubSubType;

transport::EndpointOptions StateEndpoint() {
  transport::EndpointOptions o;
  o.profile = "glocal_state";
  o.depth = 1;
  return o;
}

class PlanningNode final : public transport::Node {
 public:
  PlanningNode(const PlanningConfig& config,
               std::unique_ptr<transport::Subscriber<OdometryType>> odometry,
               std::unique_ptr<transport::Subscriber<PathType>> route,
               std::unique_ptr<transport::Publisher<msg::CommandPubSubType>> command,
               std::unique_ptr<transport::Publisher<msg::StatusPubSubType>> status)
      : config_(config),
        odometry_(std::move(odometry)),
        route_(std::move(route)),
        command_(std::move(command)),
        status_(std::move(status)) {}

  Status Step(const transport::Tick& tick) override {
    for (auto& r : route_->TakeBefore(tick.time)) {
      published_route_.clear();
      for (const auto& p : r->poses()) {
        const auto& w = p.pose().position();
        published_route_.emplace_back(w.x(), w.y(), w.z());
      }
      have_published_route_ = true;
    }
    for (auto& o : odometry_->TakeBefore(tick.time)) {
      odometry_T_O_B_ = Pose4Dof::FromTransform(transport::FromWire(o->pose().pose()));
    }
    if (!odometry_T_O_B_) return Status::Ok();  // tick 0: nothing measured yet
    if (!planner_) {
      std::vector<Vector3> route = config_.route.Points();
      if (route.empty()) {
        if (!have_published_route_)
          return Error{"no route: the simulator published none by the first odometry"};
        route = published_route_;
        if (route.empty()) {
          return Error{"no route: route.waypoints is empty and the world has no generated route"};
        }
      }
      auto created = RoutePlanner::Create(config_.route, std::move(route), odometry_T_O_B_->yaw());
      if (!created.ok()) return Error{created.reason()};
      planner_.emplace(std::move(created).value());
      spdlog::info("route planner: {:.1f} m route", planner_->length_m());
    }
    const bool was_done = planner_->done();
    const RouteCommand c = planner_->Update(*odometry_T_O_B_);
    if (planner_->done() && !was_done) {
      spdlog::info("route complete at t = {:.1f} s", tick.time.seconds());
    }

    msg::Command command;
    command.header().stamp(transport::ToWire(tick.time));
    command.header().frame(glocal_msgs::common::FRAME_ODOMETRY);
    command.header().seq(seq_);
    command.target_O(transport::ToWire(c.target_O));
    command.max_speed_mps(c.max_speed_mps);
    command.hold(c.hold);
    if (Status s = command_->Write(command); !s.ok()) return s;

    msg::Status status;
    status.header() = command.header();
    status.state(planner_->done() ? msg::STATE_FINISHED : msg::STATE_LOCAL);
    status.reason(planner_->done() ? "route complete" : "flying the route");
    if (Status s = status_->Write(status); !s.ok()) return s;
    ++seq_;
    return Status::Ok();
  }

  std::string EndRunRequest() const override {
    return config_.end_run_when_done && planner_ && planner_->done() ? "route complete" : "";
  }

  nlohmann::json Summary() const override {
    return {{"planner", config_.planner},
            {"commands", seq_},
            {"route_length_m", planner_ ? planner_->length_m() : 0.0},
            {"route_progress_m", planner_ ? planner_->progress_m() : 0.0},
            {"done", planner_ && planner_->done()}};
  }

 private:
  PlanningConfig config_;
  std::unique_ptr<transport::Subscriber<OdometryType>> odometry_;
  std::unique_ptr<transport::Subscriber<PathType>> route_;
  std::unique_ptr<transport::Publisher<msg::CommandPubSubType>> command_;
  std::unique_ptr<transport::Publisher<msg::StatusPubSubType>> status_;
  std::vector<Vector3> published_route_;
  bool have_published_route_ = false;
  std::optional<Pose4Dof> odometry_T_O_B_;
  std::optional<RoutePlanner> planner_;
  uint64_t seq_ = 0;
};

}  // namespace

Result<std::unique_ptr<transport::Node>> MakePlanningNode(const PlanningConfig& config,
                                                          transport::NodeContext& context) {
  if (config.planner == "explore") return MakeExploreNode(config, context);
  transport::SubscriberOptions<OdometryType> odometry_options;
  odometry_options.queue_capacity = 8;
  auto odometry = transport::Subscriber<OdometryType>::Create(context.participant,
                                                              topics::kOdometry, odometry_options);
  if (!odometry.ok()) return Error{odometry.reason()};
  transport::SubscriberOptions<PathType> route_options;
  route_options.endpoint = StateEndpoint();
  route_options.queue_capacity = 1;
  auto route =
      transport::Subscriber<PathType>::Create(context.participant, topics::kRoute, route_options);
  if (!route.ok()) return Error{route.reason()};
  auto command = transport::Publisher<msg::CommandPubSubType>::Create(
      context.participant, topics::kCommand, transport::EndpointOptions{});
  if (!command.ok()) return Error{command.reason()};
  auto status = transport::Publisher<msg::StatusPubSubType>::Create(
      context.participant, topics::kPlannerStatus, transport::EndpointOptions{});
  if (!status.ok()) return Error{status.reason()};
  return std::unique_ptr<transport::Node>(
      std::make_unique<PlanningNode>(config, std::move(odometry).value(), std::move(route).value(),
                                     std::move(command).value(), std::move(status).value()));
}

}  // namespace glocal::planning
