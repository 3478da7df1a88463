#include "glocal/frontiers/node/frontiers_node.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>
#include <string>

#include <spdlog/spdlog.h>

#include "glocal/common/fnv.h"
#include "glocal/frontiers/path_service.h"
#include "glocal/frontiers/submap_frontiers.h"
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

void FrontiersConfig::Validate(ConfigErrors& e) const {
  e.Check(std::isfinite(update_period_s) && update_period_s > 0.0, "update_period_s",
          update_period_s, "must be finite and > 0");
  e.Check(esdf.conservative, "esdf.conservative", esdf.conservative,
          "must be true: skeletons clear the conservative distance");
  e.Check(path.verify_skeleton_edges || path.robot_radius_m <= skeleton.robot_radius_m,
          "path.robot_radius_m", path.robot_radius_m,
          "must not exceed skeleton.robot_radius_m (" + std::to_string(skeleton.robot_radius_m) +
              "), the radius the skeletons' edges clear, unless path.verify_skeleton_edges");
  // The most a segment check asks of a voxel: the radius, half the sampling spacing (at most a
  // quarter voxel) and half the voxel diagonal; the ESDF never stores more than its clamp.
  const voxel::Grid grid(tracker.layer);
  const double needed = path.robot_radius_m + 0.25 * grid.voxel_size() + voxel::HalfDiagonal(grid);
  e.Check(needed < esdf.max_distance_m, "esdf.max_distance_m", esdf.max_distance_m,
          "must exceed path.robot_radius_m plus a quarter voxel plus half a voxel diagonal (" +
              std::to_string(needed) + " m): the clearance segments are checked against");
}

namespace {

namespace mapping = glocal_msgs::mapping;
using TsdfType = mapping::TsdfBlockBatchPubSubType;
using FrontierSetType = glocal_msgs::frontiers::FrontierSetPubSubType;
using RequestType = glocal_msgs::frontiers::GlobalPathRequestPubSubType;
using ResponseType = glocal_msgs::frontiers::GlobalPathResponsePubSubType;

constexpr uint32_t kWindowMapId = 0;

double Ms(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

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
        tracker_(config.tracker),
        esdf_(config.esdf),
        window_(config.tracker.layer, kWindowMapId) {}

  Status Step(const transport::Tick& tick) override {
    const auto requests = e_.requests->TakeBefore(tick.time);
    // A request is answered with a set brought up to date in the same step, not with one up to
    // update_period_s old (which sent the robot to frontiers it had just seen).
    if (Status s = Update(tick, /*now=*/!requests.empty()); !s.ok()) return s;
    return AnswerRequests(requests, tick.time);
  }

  nlohmann::json Summary() const override {
    nlohmann::json paths = paths_;
    paths["search_ms"] = path_ms_;
    paths["max_search_ms"] = max_path_ms_;
    return {{"submaps", tracker_.submaps().size()},
            {"assembler", e_.submaps->stats().ToJson()},
            {"submap_blocks_overwritten", e_.submaps->overwritten()},
            {"window_blocks_overwritten", overwritten_},
            {"updates", updates_},
            {"published", published_},
            {"frontiers_hash", frontiers_hash_},
            {"last_set", LastSet()},
            {"paths", paths},
            {"candidates_ms", candidates_ms_},
            {"esdf_ms", esdf_ms_},
            {"skeleton_ms", skeleton_ms_},
            {"update_ms", update_ms_},
            {"skeleton_vertices", skeleton_vertices_},
            {"skeleton_edges", skeleton_edges_},
            {"clearance_bytes", clearance_bytes_}};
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
      tracker_.SetPoses(transport::PosesFromWire(*m));
      pose_version_ = m->version();
    }
    for (voxel::Submap& s : e_.submaps->Take(tick.time)) AddSubmap(s);

    if (!now && tick.time < next_update_) return Status::Ok();
    next_update_ = tick.time + SimTime::FromSeconds(config_.update_period_s);
    const auto t0 = std::chrono::steady_clock::now();
    const WindowView window(window_.tsdf());
    const float free_distance = static_cast<float>(config_.tracker.candidates.free_distance_m);
    const std::vector<voxel::VoxelIndex> window_candidates =
        CandidatesOf(window_.tsdf(), [free_distance](const voxel::wire::TsdfWireVoxel& v) {
          return v.observed() && v.distance_m > free_distance;
        });
    set_ = tracker_.Update(&window, window_candidates);
    update_ms_ += Ms(std::chrono::steady_clock::now() - t0);
    ++updates_;
    return Publish(*set_, tick.time);
  }

  nlohmann::json LastSet() const {
    if (!set_) return nlohmann::json::object();
    return {{"clusters", set_->clusters.size()},
            {"candidates", set_->candidates},
            {"window_candidates", set_->window_candidates},
            {"active", set_->active},
            {"small_clusters", set_->small_clusters},
            {"explored", set_->explored()},
            {"pose_version", pose_version_}};
  }

  // Answers the requests with the newest set and the current submaps, stamped `now`.
  Status AnswerRequests(const std::vector<transport::Subscriber<RequestType>::Ptr>& requests,
                        SimTime now) {
    if (requests.empty()) return Status::Ok();
    const std::map<uint32_t, Pose4Dof> poses = tracker_.placed_poses();
    const SubmapsView view(clearances_, poses, tracker_.spatial_index(),
                           voxel::Grid(config_.tracker.layer));
    const PathSearch search(config_.path, SkeletonsIn(skeletons_), poses, tracker_.spatial_index(),
                            view);
    for (const auto& r : requests) {
      PathRequest request{.start_O = FromWire(r->start_O()),
                          .to_closest_frontier = r->to_closest_frontier(),
                          .goal_O = FromWire(r->goal_O()),
                          .avoid_O = {}};
      for (const auto& a : r->avoid_O()) request.avoid_O.push_back(FromWire(a));
      const auto t0 = std::chrono::steady_clock::now();
      const PathAnswer answer = AnswerPathRequest(
          request, set_ ? &*set_ : nullptr, tracker_.submaps().size(), search, config_.choice);
      const double ms = Ms(std::chrono::steady_clock::now() - t0);
      path_ms_ += ms;
      max_path_ms_ = std::max(max_path_ms_, ms);
      paths_[StatusName(answer.status)] = paths_.value(StatusName(answer.status), 0) + 1;
      if (answer.status != PathStatus::kFound) {
        spdlog::info("frontiers: path request {} from ({:.2f}, {:.2f}, {:.2f}): {}",
                     r->request_id(), request.start_O.x(), request.start_O.y(), request.start_O.z(),
                     answer.reason);
        for (const FrontierCluster& c : set_ ? set_->clusters : std::vector<FrontierCluster>{}) {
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

  static const char* StatusName(PathStatus status) {
    switch (status) {
      case PathStatus::kFound:
        return "found";
      case PathStatus::kNoFrontierLeft:
        return "no_frontier_left";
      case PathStatus::kUnreachable:
        return "unreachable";
      case PathStatus::kNoStart:
        return "no_start";
      case PathStatus::kRejected:
        return "rejected";
    }
    return "unknown";
  }

  void AddSubmap(const voxel::Submap& s) {
    auto t0 = std::chrono::steady_clock::now();
    SubmapFrontiers frontiers = ComputeSubmapFrontiers(s, config_.tracker.candidates);
    candidates_ms_ += Ms(std::chrono::steady_clock::now() - t0);
    t0 = std::chrono::steady_clock::now();
    voxel::EsdfLayer esdf(s.tsdf.config());
    esdf_.Update(s.tsdf, esdf);
    esdf_ms_ += Ms(std::chrono::steady_clock::now() - t0);
    t0 = std::chrono::steady_clock::now();
    SkeletonGraph skeleton = BuildSkeleton(esdf, config_.skeleton);
    skeleton_ms_ += Ms(std::chrono::steady_clock::now() - t0);
    skeleton_vertices_ += skeleton.num_vertices();
    skeleton_edges_ += skeleton.num_edges();
    if (Status st = tracker_.AddSubmap(std::move(frontiers)); !st.ok()) {
      spdlog::warn("frontiers: submap {} not added: {}", s.id, st.reason());
      return;
    }
    skeletons_.emplace(s.id, std::move(skeleton));
    const SubmapClearance& clearance =
        clearances_.emplace(s.id, SubmapClearance(esdf)).first->second;
    clearance_bytes_ += clearance.MemoryBytes();
  }

  Status Publish(const FrontierSet& set, SimTime stamp) {
    glocal_msgs::frontiers::FrontierSet m;
    m.header().stamp(transport::ToWire(stamp));
    m.header().frame(glocal_msgs::common::FRAME_ODOMETRY);
    m.header().seq(published_);
    m.submap_poses_version(pose_version_);
    const std::map<uint32_t, Pose4Dof> placed = tracker_.placed_poses();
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
  FrontierTracker tracker_;
  voxel::EsdfIntegrator esdf_;
  voxel::wire::MapMirror window_;
  std::map<uint32_t, SkeletonGraph> skeletons_;
  std::map<uint32_t, SubmapClearance> clearances_;
  std::optional<FrontierSet> set_;                   // the newest, as published
  nlohmann::json paths_ = nlohmann::json::object();  // answers by status
  uint64_t responses_ = 0, clearance_bytes_ = 0;
  double path_ms_ = 0.0, max_path_ms_ = 0.0;
  SimTime next_update_;
  uint64_t pose_version_ = 0;
  uint64_t updates_ = 0, published_ = 0, overwritten_ = 0, frontiers_hash_ = 0;
  uint64_t skeleton_vertices_ = 0, skeleton_edges_ = 0;
  double candidates_ms_ = 0.0, esdf_ms_ = 0.0, skeleton_ms_ = 0.0, update_ms_ = 0.0;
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
  return std::unique_ptr<transport::Node>(std::make_unique<FrontiersNode>(config, std::move(e)));
}

}  // namespace glocal::frontiers
