#include "glocal/frontiers/node/frontiers_node.h"

#include <chrono>
#include <cmath>
#include <map>
#include <string>

#include <spdlog/spdlog.h>

#include "glocal/common/fnv.h"
#include "glocal/frontiers/submap_frontiers.h"
#include "glocal/transport/convert.h"
#include "glocal/transport/publisher.h"
#include "glocal/transport/subscriber.h"
#include "glocal/transport/topics.h"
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
}

namespace {

namespace mapping = glocal_msgs::mapping;
using TsdfType = mapping::TsdfBlockBatchPubSubType;
using PosesType = glocal_msgs::submaps::SubmapPosesPubSubType;
using FrontierSetType = glocal_msgs::frontiers::FrontierSetPubSubType;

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
  std::unique_ptr<transport::Subscriber<PosesType>> poses;
  std::unique_ptr<transport::Publisher<FrontierSetType>> frontiers;
};

class FrontiersNode final : public transport::Node {
 public:
  FrontiersNode(const FrontiersConfig& config, Endpoints e)
      : config_(config),
        e_(std::move(e)),
        tracker_(config.tracker),
        esdf_(config.esdf),
        window_(config.tracker.layer, kWindowMapId) {}

  Status Step(const transport::Tick& tick) override {
    for (const auto& b : e_.window->TakeBefore(tick.time)) {
      if (!b.valid()) {
        ++overwritten_;
        continue;
      }
      if (Status s = window_.Apply(*b); !s.ok()) spdlog::warn("frontiers: window: {}", s.reason());
    }
    for (const auto& m : e_.poses->TakeBefore(tick.time)) {
      std::map<uint32_t, Pose4Dof> poses;
      for (const auto& p : m->poses()) poses[p.submap_id()] = transport::FromWire(p.T_O_M());
      tracker_.SetPoses(poses);
      pose_version_ = m->version();
    }
    for (voxel::Submap& s : e_.submaps->Take(tick.time)) AddSubmap(s);

    if (tick.time < next_update_) return Status::Ok();
    next_update_ = tick.time + SimTime::FromSeconds(config_.update_period_s);
    const auto t0 = std::chrono::steady_clock::now();
    const WindowView window(window_.tsdf());
    const FrontierSet set = tracker_.Update(&window);
    update_ms_ += Ms(std::chrono::steady_clock::now() - t0);
    ++updates_;
    last_ = {{"clusters", set.clusters.size()},
             {"candidates", set.candidates},
             {"active", set.active},
             {"small_clusters", set.small_clusters},
             {"explored", set.explored()}};
    return Publish(set, tick.time);
  }

  nlohmann::json Summary() const override {
    return {{"submaps", tracker_.submaps().size()},
            {"assembler", e_.submaps->stats().ToJson()},
            {"submap_blocks_overwritten", e_.submaps->overwritten()},
            {"window_blocks_overwritten", overwritten_},
            {"updates", updates_},
            {"published", published_},
            {"frontiers_hash", frontiers_hash_},
            {"last_set", LastSet()},
            {"candidates_ms", candidates_ms_},
            {"esdf_ms", esdf_ms_},
            {"skeleton_ms", skeleton_ms_},
            {"update_ms", update_ms_},
            {"skeleton_vertices", skeleton_vertices_},
            {"skeleton_edges", skeleton_edges_}};
  }

 private:
  nlohmann::json LastSet() const {
    nlohmann::json j = last_;
    j["pose_version"] = pose_version_;
    return j;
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
      // Anchored to a submap that owns it, so the centroid follows later pose corrections.
      const uint32_t owner = c.owners.front();
      const Eigen::Vector3d p_M = placed.at(owner).Inverse() * c.centroid_O;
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
  std::map<uint32_t, SkeletonGraph> skeletons_;     // for the path service
  nlohmann::json last_ = nlohmann::json::object();  // the newest set's counts
  SimTime next_update_;
  uint64_t pose_version_ = 0;
  uint64_t updates_ = 0, published_ = 0, overwritten_ = 0, frontiers_hash_ = 0;
  uint64_t skeleton_vertices_ = 0, skeleton_edges_ = 0;
  double candidates_ms_ = 0.0, esdf_ms_ = 0.0, skeleton_ms_ = 0.0, update_ms_ = 0.0;
};

Status ValidPoses(const glocal_msgs::submaps::SubmapPoses& m) {
  for (const auto& p : m.poses()) {
    const Pose4Dof pose = transport::FromWire(p.T_O_M());
    if (!pose.position().allFinite() || !std::isfinite(pose.yaw())) {
      return Error{"submap " + std::to_string(p.submap_id()) + " has a non-finite pose"};
    }
  }
  return Status::Ok();
}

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
  transport::SubscriberOptions<PosesType> pose_options;
  pose_options.endpoint.profile = "glocal_state";
  pose_options.endpoint.depth = 1;
  pose_options.queue_capacity = 4;
  pose_options.validate = ValidPoses;
  auto poses = transport::Subscriber<PosesType>::Create(context.participant, topics::kSubmapPoses,
                                                        pose_options);
  if (!poses.ok()) return Error{poses.reason()};
  e.poses = std::move(poses).value();
  transport::EndpointOptions set_options;
  set_options.profile = "glocal_state";
  set_options.depth = 1;
  auto frontiers = transport::Publisher<FrontierSetType>::Create(context.participant,
                                                                 topics::kFrontierSet, set_options);
  if (!frontiers.ok()) return Error{frontiers.reason()};
  e.frontiers = std::move(frontiers).value();
  return std::unique_ptr<transport::Node>(std::make_unique<FrontiersNode>(config, std::move(e)));
}

}  // namespace glocal::frontiers
