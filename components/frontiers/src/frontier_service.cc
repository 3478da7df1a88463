#include "glocal/frontiers/frontier_service.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <utility>

#include "glocal/common/parallel.h"
#include "glocal/frontiers/submap_frontiers.h"
#include "glocal/voxel/queries.h"

namespace glocal::frontiers {

namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

const FrontiersConfig& Validated(const FrontiersConfig& config) {
  const ConfigErrors errors = ValidateConfig(config, "frontiers");
  if (!errors.ok()) Die("invalid FrontiersConfig:\n" + errors.ToString());
  return config;
}

}  // namespace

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

nlohmann::json FrontierServiceStats::ToJson() const {
  nlohmann::json paths = nlohmann::json::object();
  for (const auto& [status, count] : answers) paths[status] = count;
  paths["search_ms"] = path_ms;
  paths["max_search_ms"] = max_path_ms;
  return {{"updates", updates},
          {"paths", paths},
          {"candidates_ms", candidates_ms},
          {"esdf_ms", esdf_ms},
          {"skeleton_ms", skeleton_ms},
          {"update_ms", update_ms},
          {"skeleton_vertices", skeleton_vertices},
          {"skeleton_edges", skeleton_edges},
          {"clearance_bytes", clearance_bytes}};
}

const char* PathStatusName(PathStatus status) {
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

FrontierService::FrontierService(const FrontiersConfig& config)
    : config_(Validated(config)), tracker_(config.tracker), esdf_(config.esdf) {}

Status FrontierService::AddSubmap(const voxel::Submap& submap) {
  if (tracker_.submaps().contains(submap.id))
    return Error{"submap " + std::to_string(submap.id) + " was added before"};
  // The candidates and the ESDF with its skeleton do not depend on each other: side by side.
  std::optional<SubmapFrontiers> frontiers;
  voxel::EsdfLayer esdf(submap.tsdf.config());
  SkeletonGraph skeleton;
  ParallelFor(2, 2, [&](size_t task) {
    auto t0 = std::chrono::steady_clock::now();
    if (task == 0) {
      frontiers = ComputeSubmapFrontiers(submap, config_.tracker.candidates);
      stats_.candidates_ms += MsSince(t0);
      return;
    }
    esdf_.Update(submap.tsdf, esdf);
    stats_.esdf_ms += MsSince(t0);
    t0 = std::chrono::steady_clock::now();
    skeleton = BuildSkeleton(esdf, config_.skeleton);
    stats_.skeleton_ms += MsSince(t0);
  });
  if (Status s = tracker_.AddSubmap(std::move(*frontiers)); !s.ok()) return s;
  stats_.skeleton_vertices += skeleton.num_vertices();
  stats_.skeleton_edges += skeleton.num_edges();
  skeletons_.emplace(submap.id, std::move(skeleton));
  const SubmapClearance& clearance =
      clearances_.emplace(submap.id, SubmapClearance(esdf)).first->second;
  stats_.clearance_bytes += clearance.MemoryBytes();
  return Status::Ok();
}

const FrontierSet& FrontierService::Update(const ObservedView* also_observed,
                                           std::span<const voxel::VoxelIndex> window_candidates_O) {
  const auto t0 = std::chrono::steady_clock::now();
  set_ = tracker_.Update(also_observed, window_candidates_O);
  stats_.update_ms += MsSince(t0);
  ++stats_.updates;
  return *set_;
}

PathAnswer FrontierService::Answer(const PathRequest& request) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::map<uint32_t, Pose4Dof> poses = tracker_.placed_poses();
  const SubmapsView view(clearances_, poses, tracker_.spatial_index(),
                         voxel::Grid(config_.tracker.layer));
  const PathSearch search(config_.path, SkeletonsIn(skeletons_), poses, tracker_.spatial_index(),
                          view);
  PathAnswer answer =
      AnswerPathRequest(request, set(), tracker_.submaps().size(), search, config_.choice);
  const double ms = MsSince(t0);
  stats_.path_ms += ms;
  stats_.max_path_ms = std::max(stats_.max_path_ms, ms);
  ++stats_.answers[PathStatusName(answer.status)];
  return answer;
}

}  // namespace glocal::frontiers
