#include "glocal/frontiers/node/frontiers_node.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <string>

#include <spdlog/spdlog.h>

#include "glocal/common/fnv.h"
#include "glocal/frontiers/submap_frontiers.h"
#include "glocal/submaps/persistence.h"
#include "glocal/submaps/pose_graph_state.h"
#include "glocal/transport/convert.h"
#include "glocal/transport/publisher.h"
#include "glocal/transport/submap_poses.h"
#include "glocal/transport/subscriber.h"
#include "glocal/transport/topics.h"
#include "glocal/voxel/queries.h"
#include "glocal/voxel/wire/map_mirror.h"
#include "glocal/voxel/wire/submap_receiver.h"
#include "glocal_msgs/frontiersPubSubTypes.h"
#include "glocal_msgs/mappingPubSubTypes.h"
#include "glocal_msgs/submapsPubSubTypes.h"

namespace glocal::frontiers {

namespace {

namespace mapping = glocal_msgs::mapping;
using TsdfType = mapping::TsdfBlockBatchPubSubType;
using FrontierSetType = glocal_msgs::frontiers::FrontierSetPubSubType;
using RequestType = glocal_msgs::frontiers::GlobalPathRequestPubSubType;
using ResponseType = glocal_msgs::frontiers::GlobalPathResponsePubSubType;

constexpr uint32_t kWindowMapId = 0;

// What the sliding window has observed, from its mirrored TSDF.
class WindowView final : public ObservedView {
 public:
  explicit WindowView(const voxel::wire::TsdfWireLayer& layer) : layer_(layer) {}
  bool Observed(const Eigen::Vector3d& p_O) const override {
    const voxel::wire::TsdfWireVoxel* v = layer_.FindVoxel(layer_.grid().VoxelOf(p_O));
    return v != nullptr && v->observed();
  }

 private:
  const voxel::wire::TsdfWireLayer& layer_;
};

struct Endpoints {
  std::unique_ptr<voxel::wire::SubmapReceiver> submaps;
  std::unique_ptr<transport::LoanSubscriber<TsdfType>> window;
  std::unique_ptr<transport::SubmapPosesReader> poses;
  std::unique_ptr<transport::Publisher<FrontierSetType>> frontiers;
  std::unique_ptr<transport::Subscriber<RequestType>> requests;
  std::unique_ptr<transport::Publisher<ResponseType>> responses;
};

uint8_t ToWire(PathStatus status) {
  switch (status) {
    case PathStatus::kFound:
      return glocal_msgs::frontiers::PATH_FOUND;
    case PathStatus::kNoFrontierLeft:
      return glocal_msgs::frontiers::PATH_NO_FRONTIER_LEFT;
    case PathStatus::kUnreachable:
      return glocal_msgs::frontiers::PATH_UNREACHABLE;
    case PathStatus::kNoStart:
      return glocal_msgs::frontiers::PATH_NO_START;
    case PathStatus::kRejected:
      return glocal_msgs::frontiers::PATH_REJECTED;
  }
  Die("frontiers: unknown path status");
}

Eigen::Vector3d FromWire(const glocal_msgs::common::Vector3& v) { return {v.x(), v.y(), v.z()}; }

class FrontiersNode final : public transport::Node {
 public:
  FrontiersNode(const FrontiersConfig& config, Endpoints e)
      : config_(config),
        e_(std::move(e)),
        service_(config),
        window_(config.tracker.layer, kWindowMapId) {}

  // A restarted process takes up what the submaps process persisted in the run folder: every
  // stored submap and the stored pose graph's poses. The submaps finished while it was down
  // came and went on the wire; without them their space would read as unobserved. Nothing
  // stored (a first start, or persistence off): nothing to do.
  Status Restore(const std::filesystem::path& store) {
    if (!std::filesystem::exists(store)) return Status::Ok();
    Result<std::vector<voxel::Submap>> submaps = submaps::LoadStoredSubmaps(store);
    if (!submaps.ok()) return Error{"cannot restore: " + submaps.reason()};
    Result<std::optional<submaps::PoseGraphState>> graph = submaps::LoadStoredPoseGraph(store);
    if (!graph.ok()) return Error{"cannot restore: " + graph.reason()};
    for (const voxel::Submap& s : *submaps) {
      if (Status st = service_.AddSubmap(s); !st.ok())
        return Error{"cannot restore submap " + std::to_string(s.id) + ": " + st.reason()};
    }
    if (*graph) service_.SetPoses(submaps::PosesInOdometry(**graph));
    restored_ = submaps->size();
    if (restored_ > 0) {
      spdlog::info("frontiers: restored {} submaps from {}", restored_, store.string());
    }
    return Status::Ok();
  }

  Status Step(const transport::Tick& tick) override {
    const auto requests = e_.requests->TakeBefore(tick.time);
    // A request is answered with a set brought up to date in the same step, not with one up to
    // update_period_s old (which sent the robot to frontiers it had just seen).
    if (Status s = Update(tick, /*now=*/!requests.empty()); !s.ok()) return s;
    return AnswerRequests(requests, tick.time);
  }

  nlohmann::json Summary() const override {
    nlohmann::json summary = service_.stats().ToJson();
    summary["submaps"] = service_.tracker().submaps().size();
    summary["restored_submaps"] = restored_;
    summary["submaps_received_twice"] = received_twice_;
    summary["assembler"] = e_.submaps->stats().ToJson();
    summary["submap_blocks_overwritten"] = e_.submaps->overwritten();
    summary["window_blocks_overwritten"] = overwritten_;
    summary["published"] = published_;
    summary["frontiers_hash"] = frontiers_hash_;
    summary["last_set"] = LastSet();
    return summary;
  }

 private:
  // Takes the window, poses and submaps stamped before the tick; every update_period_s, or now
  // if asked, brings the frontier set up to date and publishes it.
  Status Update(const transport::Tick& tick, bool now) {
    for (const auto& b : e_.window->TakeBefore(tick.time)) {
      if (!b.valid()) {
        ++overwritten_;
        continue;
      }
      if (Status s = window_.Apply(*b); !s.ok()) spdlog::warn("frontiers: window: {}", s.reason());
    }
    for (const auto& m : e_.poses->TakeBefore(tick.time)) {
      service_.SetPoses(transport::PosesFromWire(*m));
      pose_version_ = m->version();
    }
    for (voxel::Submap& s : e_.submaps->Take(tick.time)) {
      if (service_.tracker().submaps().contains(s.id)) {  // restored, then sent again
        ++received_twice_;
        continue;
      }
      if (Status st = service_.AddSubmap(s); !st.ok())
        spdlog::warn("frontiers: submap {} not added: {}", s.id, st.reason());
    }

    if (!now && tick.time < next_update_) return Status::Ok();
    // On a fixed grid of times (k periods), which a restarted process keeps too.
    const int64_t period =
        std::max<int64_t>(1, SimTime::FromSeconds(config_.update_period_s).nanoseconds());
    next_update_ = SimTime::FromNanoseconds((tick.time.nanoseconds() / period + 1) * period);
    const WindowView window(window_.tsdf());
    const float free_distance = static_cast<float>(config_.tracker.candidates.free_distance_m);
    const std::vector<voxel::VoxelIndex> window_candidates =
        CandidatesOf(window_.tsdf(), [free_distance](const voxel::wire::TsdfWireVoxel& v) {
          return v.observed() && v.distance_m > free_distance;
        });
    return Publish(service_.Update(&window, window_candidates), tick.time);
  }

  nlohmann::json LastSet() const {
    const FrontierSet* set = service_.set();
    if (set == nullptr) return nlohmann::json::object();
    return {{"clusters", set->clusters.size()},
            {"candidates", set->candidates},
            {"window_candidates", set->window_candidates},
            {"active", set->active},
            {"small_clusters", set->small_clusters},
            {"explored", set->explored()},
            {"pose_version", pose_version_}};
  }

  // Answers the requests with the newest set and the current submaps, stamped `now`.
  Status AnswerRequests(const std::vector<transport::Subscriber<RequestType>::Ptr>& requests,
                        SimTime now) {
    for (const auto& r : requests) {
      PathRequest request{.start_O = FromWire(r->start_O()),
                          .to_closest_frontier = r->to_closest_frontier(),
                          .goal_O = FromWire(r->goal_O()),
                          .avoid_O = {},
                          .exclude_O = {},
                          .exclude_radius_m = r->exclude_radius_m()};
      for (const auto& a : r->avoid_O()) request.avoid_O.push_back(FromWire(a));
      for (const auto& x : r->exclude_O()) request.exclude_O.push_back(FromWire(x));
      const PathAnswer answer = service_.Answer(request);
      const FrontierSet* set = service_.set();
      if (answer.status == PathStatus::kFound && request.to_closest_frontier && set &&
          answer.frontier_id < set->clusters.size()) {
        const FrontierCluster& c = set->clusters[answer.frontier_id];
        spdlog::info(
            "frontiers: path request {} from ({:.2f}, {:.2f}, {:.2f}): {:.1f} m to a frontier of "
            "{} voxels at ({:.2f}, {:.2f}, {:.2f}), {} clusters in all",
            r->request_id(), request.start_O.x(), request.start_O.y(), request.start_O.z(),
            answer.path.length_m, c.points_O.size(), c.centroid_O.x(), c.centroid_O.y(),
            c.centroid_O.z(), set->clusters.size());
      }
      if (answer.status != PathStatus::kFound) {
        spdlog::info("frontiers: path request {} from ({:.2f}, {:.2f}, {:.2f}): {}",
                     r->request_id(), request.start_O.x(), request.start_O.y(), request.start_O.z(),
                     answer.reason);
        for (const FrontierCluster& c : set ? set->clusters : std::vector<FrontierCluster>{}) {
          spdlog::info("frontiers:   a frontier of {} voxels at ({:.2f}, {:.2f}, {:.2f})",
                       c.points_O.size(), c.centroid_O.x(), c.centroid_O.y(), c.centroid_O.z());
        }
      }
      glocal_msgs::frontiers::GlobalPathResponse m;
      m.header().stamp(transport::ToWire(now));
      m.header().frame(glocal_msgs::common::FRAME_ODOMETRY);
      m.header().seq(responses_++);
      m.request_id(r->request_id());
      m.status(ToWire(answer.status));
      m.reason(answer.reason);
      m.frontier_id(answer.frontier_id);
      for (const AnchoredPoint& w : answer.path.waypoints) {
        glocal_msgs::frontiers::AnchoredPoint a;
        a.submap_id(w.submap_id);
        a.position_M().x(w.p_M.x());
        a.position_M().y(w.p_M.y());
        a.position_M().z(w.p_M.z());
        m.waypoints().push_back(a);
      }
      if (Status s = e_.responses->Write(m); !s.ok()) return s;
    }
    return Status::Ok();
  }

  Status Publish(const FrontierSet& set, SimTime stamp) {
    glocal_msgs::frontiers::FrontierSet m;
    m.header().stamp(transport::ToWire(stamp));
    m.header().frame(glocal_msgs::common::FRAME_ODOMETRY);
    m.header().seq(published_);
    m.submap_poses_version(pose_version_);
    const std::map<uint32_t, Pose4Dof> placed = service_.tracker().placed_poses();
    Fnv1a hash;
    for (size_t i = 0; i < set.clusters.size(); ++i) {
      const FrontierCluster& c = set.clusters[i];
      // Anchored to a submap that owns it, so the centroid follows later pose corrections; a
      // frontier of the window alone stays in O.
      const uint32_t owner =
          c.owners.empty() ? glocal_msgs::frontiers::ANCHOR_ODOMETRY : c.owners.front();
      const Eigen::Vector3d p_M = c.owners.empty()
                                      ? c.centroid_O
                                      : Eigen::Vector3d(placed.at(owner).Inverse() * c.centroid_O);
      glocal_msgs::frontiers::Frontier f;
      f.frontier_id(static_cast<uint32_t>(i));
      f.centroid().submap_id(owner);
      f.centroid().position_M().x(p_M.x());
      f.centroid().position_M().y(p_M.y());
      f.centroid().position_M().z(p_M.z());
      f.num_voxels(static_cast<uint32_t>(c.points_O.size()));
      m.frontiers().push_back(f);
      hash.Add(uint64_t{owner});
      hash.Add(uint64_t{c.points_O.size()});
      for (double d : {c.centroid_O.x(), c.centroid_O.y(), c.centroid_O.z()}) hash.Add(d);
    }
    frontiers_hash_ = hash.value();
    if (Status s = e_.frontiers->Write(m); !s.ok()) return s;
    ++published_;
    return Status::Ok();
  }

  FrontiersConfig config_;
  Endpoints e_;
  FrontierService service_;
  voxel::wire::MapMirror window_;
  uint64_t responses_ = 0;
  SimTime next_update_;
  uint64_t pose_version_ = 0;
  uint64_t published_ = 0, overwritten_ = 0, frontiers_hash_ = 0;
  uint64_t restored_ = 0, received_twice_ = 0;
};

}  // namespace

Result<std::unique_ptr<transport::Node>> MakeFrontiersNode(const FrontiersConfig& config,
                                                           transport::NodeContext& context) {
  if (config.tracker.layer.voxels_per_side != static_cast<int32_t>(mapping::kVoxelsPerSide)) {
    return Error{"tracker.layer.voxels_per_side " +
                 std::to_string(config.tracker.layer.voxels_per_side) +
                 ": the block batches on the wire hold blocks of " +
                 std::to_string(mapping::kVoxelsPerSide) + " voxels per side"};
  }
  Endpoints e;
  auto submaps =
      voxel::wire::SubmapReceiver::Create(context.participant, config.tracker.layer, "frontiers");
  if (!submaps.ok()) return Error{submaps.reason()};
  e.submaps = std::move(submaps).value();
  // The window's blocks as copies too (see SubmapReceiver).
  auto window = voxel::wire::SubscribeBatchCopies(context.participant, topics::kWindowTsdf);
  if (!window.ok()) return Error{window.reason()};
  e.window = std::move(window).value();
  auto poses = transport::SubscribeSubmapPoses(context.participant);
  if (!poses.ok()) return Error{poses.reason()};
  e.poses = std::move(poses).value();
  transport::EndpointOptions set_options;
  set_options.profile = "glocal_state";
  set_options.depth = 1;
  auto frontiers = transport::Publisher<FrontierSetType>::Create(context.participant,
                                                                 topics::kFrontierSet, set_options);
  if (!frontiers.ok()) return Error{frontiers.reason()};
  e.frontiers = std::move(frontiers).value();
  // Requests and answers: every one matters, small, copied (nothing to gain from zero-copy).
  transport::SubscriberOptions<RequestType> request_options;
  request_options.endpoint.profile = "glocal_stream_copy";
  request_options.endpoint.depth = 16;
  auto requests = transport::Subscriber<RequestType>::Create(
      context.participant, topics::kGlobalPathRequest, request_options);
  if (!requests.ok()) return Error{requests.reason()};
  e.requests = std::move(requests).value();
  transport::EndpointOptions response_options;
  response_options.profile = "glocal_stream_copy";
  response_options.depth = 16;
  auto responses = transport::Publisher<ResponseType>::Create(
      context.participant, topics::kGlobalPathResponse, response_options);
  if (!responses.ok()) return Error{responses.reason()};
  e.responses = std::move(responses).value();
  auto node = std::make_unique<FrontiersNode>(config, std::move(e));
  if (!context.run_dir.empty()) {
    if (Status s = node->Restore(submaps::StoreDir(context.run_dir)); !s.ok()) {
      return Error{s.reason()};
    }
  }
  return std::unique_ptr<transport::Node>(std::move(node));
}

}  // namespace glocal::frontiers
