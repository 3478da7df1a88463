#include "glocal/evaluation/node/evaluation_node.h"

#include <cinttypes>
#include <cstdio>
#include <map>

#include <spdlog/spdlog.h>

#include "glocal/transport/convert.h"
#include "glocal/transport/publisher.h"
#include "glocal/transport/subscriber.h"
#include "glocal/transport/topics.h"
#include "glocal_msgs/evaluationPubSubTypes.h"
#include "glocal_msgs/planningPubSubTypes.h"
#include "glocal_msgs/sensingPubSubTypes.h"

namespace glocal::evaluation {

namespace {

namespace sensing = glocal_msgs::sensing;
using ScanType = sensing::LidarScanPubSubType;
using TruthType = sensing::ScanTruthPubSubType;
using GroundTruthType = sensing::GroundTruthPubSubType;
using CollisionType = sensing::CollisionPubSubType;
using StatusType = glocal_msgs::planning::StatusPubSubType;
using ProgressType = glocal_msgs::evaluation::ProgressPubSubType;

template <class T>
nlohmann::json Optional(const std::optional<T>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json();
}

std::string Hex(uint64_t v) {
  char buffer[17];
  std::snprintf(buffer, sizeof(buffer), "%016" PRIx64, v);
  return buffer;
}

class EvaluationNode final : public transport::Node {
 public:
  struct Endpoints {
    std::unique_ptr<transport::LoanSubscriber<ScanType>> scan;
    std::unique_ptr<transport::Subscriber<TruthType>> scan_truth;
    std::unique_ptr<transport::Subscriber<GroundTruthType>> ground_truth;
    std::unique_ptr<transport::Subscriber<CollisionType>> collision;
    std::unique_ptr<transport::Subscriber<StatusType>> planner;
    std::unique_ptr<transport::Publisher<ProgressType>> progress;
  };

  EvaluationNode(std::unique_ptr<Evaluator> evaluator, Endpoints e)
      : evaluator_(std::move(evaluator)), e_(std::move(e)) {}

  Status Step(const transport::Tick& tick) override {
    last_time_ = tick.time;
    for (auto& g : e_.ground_truth->TakeBefore(tick.time)) {
      const SimTime stamp = transport::StampOf(*g);
      if (!evaluator_->AddPose(stamp, transport::FromWire(g->T_W_B()),
                               transport::FromWire(g->T_O_B()), g->collisions())) {
        // Only a second sender on this domain (another run) produces these.
        if (out_of_order_poses_++ == 0)
          spdlog::warn(
              "dropped a ground-truth pose at {} older than the last one (counted as "
              "dropped_out_of_order_poses; is another run on this DDS domain?)",
              stamp.ToString());
      }
    }
    for (auto& t : e_.scan_truth->TakeBefore(tick.time)) {
      truths_[t->scan_seq()] = transport::FromWire(t->T_W_S());
    }
    for (auto& scan : e_.scan->TakeBefore(tick.time)) {
      const uint64_t seq = scan->header().seq();
      const auto truth = truths_.find(seq);
      if (truth == truths_.end()) {
        if (scans_without_truth_++ == 0)
          spdlog::warn(
              "dropped scan {}: no ground truth for it (counted as "
              "dropped_scans_without_truth; is another run on this DDS domain?)",
              seq);
        continue;
      }
      if (scan->num_points() > sensing::kMaxLidarPoints) {
        ++invalid_scans_;
        spdlog::warn("dropped scan {} with num_points {} > {}", seq, scan->num_points(),
                     sensing::kMaxLidarPoints);
      } else {
        const size_t n = scan->num_points();
        evaluator_->AddScan(truth->second, std::span(scan->x().data(), n),
                            std::span(scan->y().data(), n), std::span(scan->z().data(), n));
        if (!scan.valid())
          return Error{"scan " + std::to_string(seq) + " overwritten while being read"};
      }
      truths_.erase(truths_.begin(), std::next(truth));
    }
    for (auto& c : e_.collision->TakeBefore(tick.time)) {
      (void)c;
      ++collision_events_;
    }
    for (auto& s : e_.planner->TakeBefore(tick.time)) {
      if (s->state() == glocal_msgs::planning::STATE_FINISHED && !finished_) {
        finished_ = true;
        evaluator_->NoteFinished(s->reason());
      }
    }
    const size_t rows = evaluator_->rows().size();
    if (Status s = evaluator_->Tick(tick.time); !s.ok()) return s;
    if (evaluator_->rows().size() != rows) return PublishProgress(tick.time);
    return Status::Ok();
  }

  Status Finish() override {
    auto metrics = evaluator_->Finish(last_time_);
    if (!metrics.ok()) return Error{metrics.reason()};
    metrics_ = *metrics;
    return Status::Ok();
  }

  nlohmann::json Summary() const override {
    const Metrics m = metrics_ ? *metrics_ : evaluator_->Current();
    return {{"world", evaluator_->world().description},
            {"collision_events", collision_events_},
            {"dropped_invalid_scans", invalid_scans_},
            {"dropped_scans_without_truth", scans_without_truth_},
            {"dropped_out_of_order_poses", out_of_order_poses_},
            {"scan_queue",
             {{"received", e_.scan->stats().received},
              {"dropped_overflow", e_.scan->stats().dropped_overflow}}},
            {"metrics",
             {{"coverage_percent", m.coverage_percent},
              {"coverage_reachable_percent", m.coverage_reachable_percent},
              {"observed_volume_m3", m.observed_volume_m3},
              {"reachable_volume_m3", m.reachable_volume_m3},
              {"t50_s", Optional(m.t50_s)},
              {"t90_s", Optional(m.t90_s)},
              {"finished", m.finished},
              {"finished_reason", m.finished_reason},
              {"collided", m.collided},
              {"collisions", m.collisions},
              {"distance_m", m.distance_m},
              {"drift_position_m_per_100m", Optional(m.drift_position_m_per_100m)},
              {"drift_yaw_deg_per_100m", Optional(m.drift_yaw_deg_per_100m)},
              {"position_error_final_m", m.position_error_final_m},
              {"yaw_error_final_deg", m.yaw_error_final_deg},
              {"position_error_max_m", m.position_error_max_m},
              {"trajectory_hash", Hex(m.trajectory_hash)},
              {"scans", m.scans}}}};
  }

 private:
  Status PublishProgress(SimTime now) {
    const TimeSeriesRow& row = evaluator_->rows().back();
    glocal_msgs::evaluation::Progress p;
    p.header().stamp(transport::ToWire(now));
    p.header().frame(glocal_msgs::common::FRAME_WORLD);
    p.header().seq(evaluator_->rows().size());
    p.explored_volume_m3(row.observed_volume_m3);
    p.coverage(row.coverage_reachable_percent / 100.0);
    p.distance_travelled_m(row.distance_m);
    p.position_error_m(row.position_error_m);
    p.collisions(static_cast<uint32_t>(row.collisions));
    return e_.progress->Write(p);
  }

  std::unique_ptr<Evaluator> evaluator_;
  Endpoints e_;
  std::map<uint64_t, Transform> truths_;
  SimTime last_time_ = SimTime::Zero();
  uint64_t collision_events_ = 0;
  uint64_t invalid_scans_ = 0;
  uint64_t scans_without_truth_ = 0;
  uint64_t out_of_order_poses_ = 0;
  bool finished_ = false;
  std::optional<Metrics> metrics_;
};

template <class PubSubT>
Result<std::unique_ptr<transport::Subscriber<PubSubT>>> Sub(transport::Participant& p,
                                                            const char* topic, size_t capacity) {
  transport::SubscriberOptions<PubSubT> options;
  options.queue_capacity = capacity;
  return transport::Subscriber<PubSubT>::Create(p, topic, options);
}

}  // namespace

Result<std::unique_ptr<transport::Node>> MakeEvaluationNode(const EvaluationConfig& config,
                                                            transport::NodeContext& context) {
  auto evaluator = Evaluator::Create(config, context.run_dir);
  if (!evaluator.ok()) return Error{evaluator.reason()};
  spdlog::info("evaluating in {}: {:.0f} m3 reachable", (*evaluator)->world().description,
               (*evaluator)->Current().reachable_volume_m3);
  auto& p = context.participant;
  EvaluationNode::Endpoints e;
  // The writer's pool (8) must exceed this queue so no held scan is reused.
  auto scan = transport::LoanSubscriber<ScanType>::Create(p, topics::kLidarScan, {}, 4);
  if (!scan.ok()) return Error{scan.reason()};
  e.scan = std::move(scan).value();
  auto truth = Sub<TruthType>(p, topics::kScanTruth, 16);
  if (!truth.ok()) return Error{truth.reason()};
  e.scan_truth = std::move(truth).value();
  auto ground_truth = Sub<GroundTruthType>(p, topics::kGroundTruth, 16);
  if (!ground_truth.ok()) return Error{ground_truth.reason()};
  e.ground_truth = std::move(ground_truth).value();
  auto collision = Sub<CollisionType>(p, topics::kCollision, 64);
  if (!collision.ok()) return Error{collision.reason()};
  e.collision = std::move(collision).value();
  auto planner = Sub<StatusType>(p, topics::kPlannerStatus, 16);
  if (!planner.ok()) return Error{planner.reason()};
  e.planner = std::move(planner).value();
  auto progress = transport::Publisher<ProgressType>::Create(p, topics::kProgress,
                                                             transport::EndpointOptions{});
  if (!progress.ok()) return Error{progress.reason()};
  e.progress = std::move(progress).value();
  return std::unique_ptr<transport::Node>(
      std::make_unique<EvaluationNode>(std::move(evaluator).value(), std::move(e)));
}

}  // namespace glocal::evaluation
