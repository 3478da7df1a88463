#pragma once

// The frontier service without DDS: what it keeps of each finished submap and how it answers.
// On arrival, once per submap: its frontier candidates (into the FrontierTracker), its ESDF, the
// skeleton built on that ESDF, and the ESDF's one-byte copy (SubmapClearance) that path searches
// check segments against. Then, at any pose configuration: the global frontier set (Update) and
// answers to path requests over the skeletons (Answer). The process (frontiers_node.h) feeds it
// from DDS; `glocal_frontiers_replay` feeds it a run's persisted submaps.

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>

#include <nlohmann/json.hpp>

#include "glocal/common/config.h"
#include "glocal/common/result.h"
#include "glocal/common/transform.h"
#include "glocal/frontiers/frontier_tracker.h"
#include "glocal/frontiers/path_search.h"
#include "glocal/frontiers/path_service.h"
#include "glocal/frontiers/skeleton.h"
#include "glocal/voxel/esdf.h"
#include "glocal/voxel/submap.h"

namespace glocal::frontiers {

// The frontier service process.
struct FrontiersConfig {
  FrontierTrackerConfig tracker;
  // Each submap's ESDF (for its skeleton), computed once on arrival; conservative distances are
  // what the skeleton clears.
  voxel::EsdfConfig esdf{.max_distance_m = 3.0, .occupied_distance_m = 0.1, .conservative = true};
  SkeletonConfig skeleton;
  // Path requests: the search over the skeletons (its radius at most the skeletons').
  PathSearchConfig path;
  // Which reachable frontier a request is answered with (closest, or the first of a tour).
  FrontierChoiceConfig choice;
  // The frontier set is brought up to date and published this often (simulated time).
  double update_period_s = 1.0;

  template <class V>
  void VisitFields(V& v) {
    v("tracker", tracker, "the global frontier set");
    v("esdf", esdf, "each submap's ESDF, for its skeleton");
    v("skeleton", skeleton, "each submap's traversability skeleton");
    v("path", path, "the global path search answering path requests");
    v("choice", choice, "which reachable frontier a request is answered with");
    v("update_period_s", update_period_s, "the frontier set is updated and published this often");
  }
  void Validate(ConfigErrors& e) const;
};

// Where the service's time went (wall clock) and what it holds.
struct FrontierServiceStats {
  uint64_t updates = 0;
  double candidates_ms = 0.0, esdf_ms = 0.0, skeleton_ms = 0.0, update_ms = 0.0;
  uint64_t skeleton_vertices = 0, skeleton_edges = 0, clearance_bytes = 0;
  double path_ms = 0.0, max_path_ms = 0.0;
  std::map<std::string, uint64_t> answers;  // by PathStatusName

  nlohmann::json ToJson() const;
};

const char* PathStatusName(PathStatus status);  // "found", "unreachable", ...

class FrontierService {
 public:
  // The config must be valid (ValidateConfig); an invalid one aborts with its errors.
  explicit FrontierService(const FrontiersConfig& config);

  // Computes and keeps the submap's candidates, skeleton and clearance. Fails (and keeps
  // nothing) for an id already added or a submap of another voxel grid.
  Status AddSubmap(const voxel::Submap& submap);
  // The newest submap poses (T_O_M), applied by the next Update (FrontierTracker::SetPoses).
  void SetPoses(const std::map<uint32_t, Pose4Dof>& poses) { tracker_.SetPoses(poses); }

  // Brings the frontier set up to date (FrontierTracker::Update) and keeps it as the newest.
  const FrontierSet& Update(const ObservedView* also_observed,
                            std::span<const voxel::VoxelIndex> window_candidates_O = {});
  // The newest set; null before the first Update.
  const FrontierSet* set() const { return set_ ? &*set_ : nullptr; }

  // Answers with the newest set, over the skeletons at the submaps' placed poses.
  PathAnswer Answer(const PathRequest& request);

  const FrontierTracker& tracker() const { return tracker_; }
  const std::map<uint32_t, SkeletonGraph>& skeletons() const { return skeletons_; }
  const std::map<uint32_t, SubmapClearance>& clearances() const { return clearances_; }
  const FrontierServiceStats& stats() const { return stats_; }
  const FrontiersConfig& config() const { return config_; }

 private:
  FrontiersConfig config_;
  FrontierTracker tracker_;
  voxel::EsdfIntegrator esdf_;
  std::map<uint32_t, SkeletonGraph> skeletons_;
  std::map<uint32_t, SubmapClearance> clearances_;
  std::optional<FrontierSet> set_;
  FrontierServiceStats stats_;
};

}  // namespace glocal::frontiers
