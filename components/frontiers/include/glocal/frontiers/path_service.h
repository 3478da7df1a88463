#pragma once

// The frontier service's path requests (paper §"Global Planning", reference §8.2): the global
// map as the path search sees it, and the answer to a request, without DDS.
//
// The global map here is the submaps, each through a compact copy of its conservative ESDF
// (SubmapClearance, one byte per voxel) at its current pose. A ball is free when one submap
// certifies it: the submap's conservative clearance at the ball's centre, read as in
// voxel::IsSphereTraversable (clearance >= r + half a voxel diagonal), with unknown space an
// obstacle; with one submap the answers are IsSegmentTraversable's. Each submap is locally
// consistent, so one submap's certificate holds up to that submap's drift; the union over submaps
// is what lets a path run through space that no single submap saw whole. A sight line is blocked
// where any submap has an occupied voxel. Path execution re-checks every segment in the sliding
// window before flying it (issue 7).

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "glocal/common/config.h"
#include "glocal/common/transform.h"
#include "glocal/frontiers/frontier_tracker.h"
#include "glocal/frontiers/path_search.h"
#include "glocal/voxel/grid.h"
#include "glocal/voxel/spatial_index.h"
#include "glocal/voxel/voxels.h"

namespace glocal::frontiers {

// A submap's conservative ESDF, one byte per voxel: unknown, occupied, or observed free with its
// conservative distance as one of up to 254 levels. The levels are the distinct distances the
// ESDF holds when there are few enough (the exact transform's distances are voxel_size * sqrt(k)
// for integers k, clamped: 226 values at the default 0.2 m voxels and 3 m clamp), so the copy is
// exact; otherwise evenly spaced levels up to the clamp, each distance rounded down to one (never
// larger than the ESDF's). Blocks with only unknown voxels are not kept.
class SubmapClearance {
 public:
  // The ESDF must have been computed with conservative distances (EsdfConfig::conservative).
  explicit SubmapClearance(const voxel::EsdfLayer& esdf);

  // Conservative clearance of the voxel (0 for unknown and occupied voxels, and outside the
  // kept blocks).
  double Clearance(const voxel::VoxelIndex& v) const;
  bool Occupied(const voxel::VoxelIndex& v) const;

  // Whether every distance is held exactly (the levels are the ESDF's own values).
  bool exact() const { return exact_; }
  const voxel::Grid& grid() const { return grid_; }
  size_t num_blocks() const { return codes_.size(); }
  size_t MemoryBytes() const;

 private:
  static constexpr uint8_t kUnknown = 0;
  static constexpr uint8_t kOccupied = 1;
  static constexpr uint8_t kFree = 2;  // kFree + i: free with clearance levels_[i]
  static constexpr size_t kMaxLevels = 256 - kFree;
  uint8_t Code(const voxel::VoxelIndex& v) const;

  voxel::Grid grid_;
  std::vector<float> levels_;  // ascending
  bool exact_ = true;
  std::unordered_map<voxel::BlockIndex, std::vector<uint8_t>, voxel::IndexHash> codes_;
};

// The submaps' clearances at their poses, as the path search's view of the global map.
// Segments are sampled as voxel::IsSegmentTraversable samples them (spacing at most half a
// voxel, both ends included, each sample's ball inflated by half the spacing). The maps, the
// poses and the index are referenced and must outlive the view; a submap the index lists
// without a clearance or a pose is skipped.
class SubmapsView final : public TraversabilityView {
 public:
  SubmapsView(const std::map<uint32_t, SubmapClearance>& clearances,
              const std::map<uint32_t, Pose4Dof>& poses, const voxel::SpatialIndex& index,
              const voxel::Grid& grid);

  bool SegmentTraversable(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O,
                          double radius_m) const override;
  bool Visible(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O) const override;

  // The largest clearance any submap certifies at p_O (0 where none observed it free).
  double ClearanceAt(const Eigen::Vector3d& p_O) const;

 private:
  struct Listed {
    const SubmapClearance* clearance;
    Transform T_M_O;
  };
  // The submaps the index lists at p_O, cached per index cell along a segment.
  const std::vector<Listed>& SubmapsAt(const Eigen::Vector3d& p_O) const;

  const std::map<uint32_t, SubmapClearance>& clearances_;
  const std::map<uint32_t, Pose4Dof>& poses_;
  const voxel::SpatialIndex& index_;
  voxel::Grid grid_;
  mutable std::unordered_map<voxel::CellIndex, std::vector<Listed>, voxel::IndexHash> cells_;
};

// A path request (GlobalPathRequest without the wire).
struct PathRequest {
  Eigen::Vector3d start_O = Eigen::Vector3d::Zero();
  bool to_closest_frontier = true;
  Eigen::Vector3d goal_O = Eigen::Vector3d::Zero();  // when not to_closest_frontier
  // Waypoints path execution found blocked: the search avoids the vertices near them
  // (PathSearchConfig::avoid_radius_m).
  std::vector<Eigen::Vector3d> avoid_O = {};
  // Frontiers path execution gave up on (e.g. one that a drifted submap's free space made up,
  // behind a wall): a closest-frontier request skips every cluster with a point within
  // exclude_radius_m of one of these.
  std::vector<Eigen::Vector3d> exclude_O = {};
  double exclude_radius_m = 0.0;
};

// kNoStart: no skeleton vertex near the start (nothing is known about the frontiers' reach).
enum class PathStatus { kFound, kNoFrontierLeft, kUnreachable, kNoStart, kRejected };

struct PathAnswer {
  PathStatus status = PathStatus::kRejected;
  std::string reason;        // why, unless found
  uint32_t frontier_id = 0;  // to_closest_frontier: the cluster's index in the frontier set
  GlobalPath path;           // when found
  PathSearchStats stats;
};

// Which frontier a "closest frontier" request is answered with.
//   closest  the closest reachable one (the paper's rule);
//   tour     beyond the paper, as FUEL orders its frontiers: the first of the shortest tour that
//            starts at the robot and visits the tour_clusters closest reachable ones, with the
//            search's path lengths from the robot and its tree distances between them
//            (ClosestGoals). Leaving a near frontier for later is worth it when the others lie
//            on the far side of it.
struct FrontierChoiceConfig {
  std::string ordering = "closest";  // closest | tour
  int32_t tour_clusters = 8;         // 1..12 (the tour is solved exactly)

  template <class V>
  void VisitFields(V& v) {
    v("ordering", ordering, "which frontier a request gets: closest | tour");
    v("tour_clusters", tour_clusters, "reachable frontiers the tour visits, closest first");
  }
  void Validate(ConfigErrors& e) const;
};

// The first stop of the shortest open tour from the start through every goal (Held-Karp, exact;
// ties go to the lower index): from_start[i] is the cost from the start to goal i, between[i][j]
// from goal i to goal j. At most 12 goals, at least 1.
size_t FirstOfShortestTour(std::span<const double> from_start,
                           const std::vector<std::vector<double>>& between);

// Answers a request with the newest frontier set (`frontiers` null: none computed yet) and the
// search over the current submaps. "No frontier left" is said only for a set that was checked
// with at least one submap placed (`submaps` > 0) and that had candidates to check
// (FrontierSet::explored); a set whose every cluster the request excludes is unreachable, not
// explored. A non-finite position or a negative radius is rejected.
PathAnswer AnswerPathRequest(const PathRequest& request, const FrontierSet* frontiers,
                             size_t submaps, const PathSearch& search,
                             const FrontierChoiceConfig& choice = {});

}  // namespace glocal::frontiers
