#include "glocal/sensing/node/sensing_node.h"

#include <spdlog/spdlog.h>

#include "glocal/transport/convert.h"
#include "glocal/transport/publisher.h"
#include "glocal/transport/subscriber.h"
#include "glocal/transport/topics.h"
#include "glocal_msgs/planningPubSubTypes.h"
#include "glocal_msgs/sensingPubSubTypes.h"
#include "ros/nav_msgsPubSubTypes.h"

namespace glocal::sensing {

namespace {

namespace msg = glocal_msgs::sensing;
using CommandType = glocal_msgs::planning::CommandPubSubType;
using OdometryType = nav_msgs::msg::dds_::Odometry_PubSubType;
using PathType = nav_msgs::msg::dds_::Path_PubSubType;

glocal_msgs::common::Header HeaderAt(SimTime stamp, uint8_t frame, uint64_t seq) {
  glocal_msgs::common::Header h;
  h.stamp(transport::ToWire(stamp));
  h.frame(frame);
  h.seq(seq);
  return h;
}

template <class PubSubT>
using Pub = std::unique_ptr<transport::Publisher<PubSubT>>;

template <class PubSubT>
Result<Pub<PubSubT>> MakePub(transport::Participant& p, const char* topic,
                             transport::EndpointOptions options = {}) {
  return transport::Publisher<PubSubT>::Create(p, topic, options);
}

class SensingNode final : public transport::Node {
 public:
  struct Endpoints {
    std::unique_ptr<transport::Subscriber<CommandType>> command;
    Pub<msg::LidarScanPubSubType> scan;
    Pub<msg::ScanTruthPubSubType> scan_truth;
    Pub<msg::GroundTruthPubSubType> ground_truth;
    Pub<OdometryType> odometry;
    Pub<msg::CollisionPubSubType> collision;
    Pub<msg::LoopClosurePubSubType> loop_closure;
    Pub<PathType> route;
  };

  SensingNode(const SensingConfig& config, std::unique_ptr<Simulator> sim, Endpoints e)
      : config_(config), sim_(std::move(sim)), e_(std::move(e)) {}

  Status Step(const transport::Tick& tick) override {
    for (auto& c : e_.command->TakeBefore(tick.time)) {
      sim_->SetCommand(transport::FromWire(c->target_O()), c->max_speed_mps(), c->hold());
      ++commands_;
    }
    out_.clear();
    sim_->AdvanceTo(tick.time, out_);
    if (tick.step == 0) {
      if (Status s = PublishRoute(tick.time); !s.ok()) return s;
    }
    for (const auto& scan : out_.scans) {
      if (Status s = PublishScan(scan); !s.ok()) return s;
    }
    for (const auto& c : out_.collisions) {
      spdlog::warn("collision {} at t = {:.2f} s, ({:.2f}, {:.2f}, {:.2f}), {:.3f} m deep", c.count,
                   c.stamp.seconds(), c.position_W.x(), c.position_W.y(), c.position_W.z(),
                   c.penetration_m);
      msg::Collision m;
      m.header(HeaderAt(c.stamp, glocal_msgs::common::FRAME_WORLD, c.count));
      m.position_W({});
      m.position_W().x(c.position_W.x());
      m.position_W().y(c.position_W.y());
      m.position_W().z(c.position_W.z());
      m.penetration_m(c.penetration_m);
      m.count(c.count);
      if (Status s = e_.collision->Write(m); !s.ok()) return s;
    }
    for (const auto& c : out_.loop_closures) {
      msg::LoopClosure m;
      m.header(HeaderAt(tick.time, glocal_msgs::common::FRAME_BODY, closures_++));
      m.stamp_a(transport::ToWire(c.stamp_from));
      m.stamp_b(transport::ToWire(c.stamp_to));
      m.T_A_B(transport::ToWire(c.T_from_to));
      std::array<double, 16> information{};
      for (int i = 0; i < 4; ++i)
        information[5 * i] = config_.place_recognition.information_diag[i];
      m.information(information);
      m.T_B_S(transport::ToWire(sim_->lidar().T_B_S()));
      if (Status s = e_.loop_closure->Write(m); !s.ok()) return s;
    }
    return PublishState(tick);
  }

  std::string EndRunRequest() const override {
    return config_.end_run_on_collision && sim_->collisions() > 0 ? "collision" : "";
  }

  nlohmann::json Summary() const override {
    return {{"world", sim_->world().description},
            {"scans", sim_->scans()},
            {"commands", commands_},
            {"collisions", sim_->collisions()},
            {"loop_closures", closures_},
            {"drift_draws", sim_->drift().draws()},
            {"command_queue",
             {{"received", e_.command->stats().received},
              {"dropped_overflow", e_.command->stats().dropped_overflow}}}};
  }

 private:
  Status PublishRoute(SimTime now) {
    nav_msgs::msg::dds_::Path_ path;
    path.header().stamp(transport::ToRosTime(now));
    path.header().frame_id("odom");
    for (const auto& p : sim_->RouteO()) {
      geometry_msgs::msg::dds_::PoseStamped_ pose;
      pose.header() = path.header();
      pose.pose(transport::ToRosPose(Pose4Dof(p, 0.0).ToTransform()));
      path.poses().push_back(pose);
    }
    return e_.route->Write(path);
  }

  Status PublishScan(const ScanSample& scan) {
    if (scan.points_S.size() > msg::kMaxLidarPoints) {
      return Error{"scan of " + std::to_string(scan.points_S.size()) + " points exceeds " +
                   std::to_string(msg::kMaxLidarPoints)};
    }
    auto loan = e_.scan->Borrow();
    if (!loan.ok()) return Error{loan.reason()};
    msg::LidarScan& m = **loan;
    m.header(HeaderAt(scan.stamp, glocal_msgs::common::FRAME_LIDAR, scan.seq));
    m.T_O_S(transport::ToWire(scan.T_O_S));
    m.num_points(static_cast<uint32_t>(scan.points_S.size()));
    for (size_t i = 0; i < scan.points_S.size(); ++i) {
      m.x()[i] = scan.points_S[i].x();
      m.y()[i] = scan.points_S[i].y();
      m.z()[i] = scan.points_S[i].z();
    }
    if (Status s = e_.scan->Write(std::move(*loan)); !s.ok()) return s;
    msg::ScanTruth truth;
    truth.header(HeaderAt(scan.stamp, glocal_msgs::common::FRAME_WORLD, scan.seq));
    truth.scan_seq(scan.seq);
    truth.T_W_S(transport::ToWire(scan.T_W_S));
    return e_.scan_truth->Write(truth);
  }

  Status PublishState(const transport::Tick& tick) {
    const Pose4Dof odom = sim_->odometry_pose_O();
    nav_msgs::msg::dds_::Odometry_ o;
    o.header().stamp(transport::ToRosTime(tick.time));
    o.header().frame_id("odom");
    o.child_frame_id("body");
    o.pose().pose(transport::ToRosPose(odom.ToTransform()));
    // Twist in the body frame, as ROS defines it: the odometry's own velocity estimate is the
    // true body velocity (the bias acts on the position).
    const Vector3 v_B = YawRotation(sim_->true_pose_W().yaw()).inverse() * sim_->velocity_W();
    o.twist().twist().linear().x(v_B.x());
    o.twist().twist().linear().y(v_B.y());
    o.twist().twist().linear().z(v_B.z());
    if (Status s = e_.odometry->Write(o); !s.ok()) return s;

    msg::GroundTruth g;
    g.header(HeaderAt(tick.time, glocal_msgs::common::FRAME_WORLD, tick.step));
    g.T_W_B(transport::ToWire(sim_->true_pose_W()));
    g.T_O_B(transport::ToWire(odom));
    g.velocity_W().x(sim_->velocity_W().x());
    g.velocity_W().y(sim_->velocity_W().y());
    g.velocity_W().z(sim_->velocity_W().z());
    g.collisions(sim_->collisions());
    return e_.ground_truth->Write(g);
  }

  SensingConfig config_;
  std::unique_ptr<Simulator> sim_;
  Endpoints e_;
  SimulatorOutput out_;
  uint64_t commands_ = 0;
  uint64_t closures_ = 0;
};

}  // namespace

Result<std::unique_ptr<transport::Node>> MakeSensingNode(const SensingConfig& config,
                                                         transport::NodeContext& context) {
  auto sim = Simulator::Create(config, context.seed);
  if (!sim.ok()) return Error{sim.reason()};
  spdlog::info("world: {}", (*sim)->world().description);
  auto& p = context.participant;
  SensingNode::Endpoints e;
  transport::SubscriberOptions<CommandType> command_options;
  command_options.queue_capacity = 16;
  auto command = transport::Subscriber<CommandType>::Create(p, topics::kCommand, command_options);
  if (!command.ok()) return Error{command.reason()};
  e.command = std::move(command).value();
  // 256 KiB scans: a small pool, larger than any reader's queue.
  transport::EndpointOptions scan_options;
  scan_options.depth = 8;
  auto scan = MakePub<msg::LidarScanPubSubType>(p, topics::kLidarScan, scan_options);
  if (!scan.ok()) return Error{scan.reason()};
  e.scan = std::move(scan).value();
  auto scan_truth = MakePub<msg::ScanTruthPubSubType>(p, topics::kScanTruth);
  if (!scan_truth.ok()) return Error{scan_truth.reason()};
  e.scan_truth = std::move(scan_truth).value();
  auto ground_truth = MakePub<msg::GroundTruthPubSubType>(p, topics::kGroundTruth);
  if (!ground_truth.ok()) return Error{ground_truth.reason()};
  e.ground_truth = std::move(ground_truth).value();
  auto odometry = MakePub<OdometryType>(p, topics::kOdometry);
  if (!odometry.ok()) return Error{odometry.reason()};
  e.odometry = std::move(odometry).value();
  auto collision = MakePub<msg::CollisionPubSubType>(p, topics::kCollision);
  if (!collision.ok()) return Error{collision.reason()};
  e.collision = std::move(collision).value();
  auto loop_closure = MakePub<msg::LoopClosurePubSubType>(p, topics::kLoopClosure);
  if (!loop_closure.ok()) return Error{loop_closure.reason()};
  e.loop_closure = std::move(loop_closure).value();
  transport::EndpointOptions state;
  state.profile = "glocal_state";
  state.depth = 1;
  auto route = MakePub<PathType>(p, topics::kRoute, state);
  if (!route.ok()) return Error{route.reason()};
  e.route = std::move(route).value();
  return std::unique_ptr<transport::Node>(
      std::make_unique<SensingNode>(config, std::move(sim).value(), std::move(e)));
}

}  // namespace glocal::sensing
