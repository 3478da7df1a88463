#pragma once

// Global frontiers that stay correct while the map deforms (paper §"Submap Frontiers",
// reference §7.2): every submap's candidates, placed in the odometry frame O with its current
// pose, meet in one 3-D spatial hash where duplicates from overlapping submaps collapse; a
// candidate that another submap (or the sliding window, or the local area) has observed is
// inactive; the active ones are clustered by region growing (26-connectivity) and clusters below
// a minimum size are dropped. An empty set after a complete check means "explored".
//
// Incremental: a submap is placed when it arrives and re-placed only when its pose moved by more
// than a threshold. Every candidate keeps one placed submap that observes it, its witness (a
// candidate's owners never observe it: it is unknown to them by construction). Placing a submap
// tests only the candidates without a witness in its spatial-index cells, and a new candidate's
// witness is searched once over the submaps the index lists there. The submaps that moved are
// all taken out, then all put back, and then every candidate of their cells whose witness moved
// (or that is new) searches once, nearest submap ids to its owner first (submaps made one after
// the other overlap most); one without a witness is tested against the moved submaps only. A
// candidate is active exactly when no placed submap observes it, whatever the order of
// placements, so the sets equal those of observer counts (the previous design, which tested
// every candidate in a placed or removed submap's cells: 12.7 M tests when the 100 submaps of
// the maze bench all moved; one submap re-placed at a time with id-ordered searches: 3-4 M; now
// 0.63 M) at a fraction of the tests. An update then costs O(active candidates) for the window
// check and clustering.

#include <cstdint>
#include <limits>
#include <map>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "glocal/common/config.h"
#include "glocal/common/result.h"
#include "glocal/common/transform.h"
#include "glocal/frontiers/submap_frontiers.h"
#include "glocal/voxel/grid.h"
#include "glocal/voxel/spatial_index.h"

namespace glocal::frontiers {

// Space observed outside the submaps (the sliding window, the local area), in O.
class ObservedView {
 public:
  virtual ~ObservedView() = default;
  virtual bool Observed(const Eigen::Vector3d& p_O) const = 0;
};

struct FrontierCluster {
  Eigen::Vector3d centroid_O = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> points_O;  // voxel centres, in the order region growing met them
  // Submaps whose candidates they are, sorted (Ours only; empty for a cluster of the sliding
  // window's own candidates alone).
  std::vector<uint32_t> owners;
};

struct FrontierSet {
  std::vector<FrontierCluster> clusters;  // by their first voxel in IndexLess order
  // Distinct candidate voxels in O (the comparison methods: their frontier voxels before the
  // window check).
  uint64_t candidates = 0;
  uint64_t window_candidates = 0;  // of them, the window's own that no submap observes (Ours)
  uint64_t active = 0;             // observed by nothing
  uint64_t small_clusters = 0;     // dropped, below the minimum size
  uint64_t rechecked = 0;          // observation tests by placements since the last update
  uint64_t replaced = 0;           // submaps re-placed because their pose moved
  // No cluster left of a map that has frontier candidates at all: submaps without a single
  // candidate (nothing observed yet, e.g. a robot that has not moved) say nothing about the rest
  // of the world. (A run once "finished" at 1.8 % coverage on such a first submap.)
  bool explored() const { return clusters.empty() && candidates > 0; }
};

struct FrontierTrackerConfig {
  voxel::LayerConfig layer;  // the submaps' voxel grid
  CandidateConfig candidates;
  voxel::SpatialIndexConfig spatial_index;
  // Clusters with fewer voxels are dropped (reference §7.2: maze 100, tunnels 200, about 4 m² of
  // frontier surface at 100).
  int32_t min_cluster_voxels = 100;
  // A submap is re-placed when its pose moved farther than either threshold since it was placed.
  double reposition_distance_m = 0.1;
  double reposition_yaw_deg = 1.0;
  // The mission's exploration bounds (reference §7's ROI), in the odometry frame: candidates
  // whose voxel centre lies outside are no frontier. Both empty: unbounded; else 3 values each.
  // In the maze, unknown space under the floor next to the free voxels a grazing ray left above
  // it formed clusters nothing could ever observe, and ended 2 of 5 runs at moderate drift as
  // "no reachable frontier left".
  std::vector<double> bounds_min_m;
  std::vector<double> bounds_max_m;

  template <class V>
  void VisitFields(V& v) {
    v("layer", layer, "voxel grid of the submaps (the sliding window's)");
    v("candidates", candidates, "per-submap frontier candidates");
    v("spatial_index", spatial_index, "coarse grid of submap ids in the odometry frame");
    v("min_cluster_voxels", min_cluster_voxels, "frontier clusters with fewer voxels are dropped");
    v("reposition_distance_m", reposition_distance_m,
      "a submap's candidates move with it once it moved farther than this");
    v("reposition_yaw_deg", reposition_yaw_deg,
      "a submap's candidates move with it once it turned by more than this");
    v("bounds_min_m", bounds_min_m,
      "exploration bounds in the odometry frame, lower corner x, y, z (empty: unbounded)");
    v("bounds_max_m", bounds_max_m, "... upper corner x, y, z (empty: unbounded)");
  }
  void Validate(ConfigErrors& e) const;
  // The bounds as a box (the whole space when unbounded). The config must be valid.
  Eigen::AlignedBox3d Bounds() const;
};

// Groups voxels (IndexLess order, distinct) by 26-connected region growing, seeded in that
// order, each group in the order growing met its voxels; groups below min_voxels are dropped and
// counted in `small`. O(voxels). Shared by Ours and the comparisons.
std::vector<std::vector<voxel::VoxelIndex>> RegionGrow(const std::vector<voxel::VoxelIndex>& voxels,
                                                       int32_t min_voxels, uint64_t& small);
// A group's voxel centres and their centroid (owners left empty).
FrontierCluster ToCluster(const std::vector<voxel::VoxelIndex>& group, const voxel::Grid& grid);

class FrontierTracker {
 public:
  // The config must be valid (ValidateConfig); an invalid one aborts with its errors.
  explicit FrontierTracker(const FrontierTrackerConfig& config);

  // Adds a submap at its newest known pose (SetPoses) or, if none came yet, its odometry pose.
  // Fails for an id already added or a submap of another voxel grid.
  Status AddSubmap(SubmapFrontiers submap);
  // The newest submap poses (T_O_M); ids not added yet are kept for when they arrive. Applied
  // by the next Update.
  void SetPoses(const std::map<uint32_t, Pose4Dof>& poses);

  // Re-places moved submaps, re-checks candidates where submaps changed, then clusters the
  // candidates observed by nothing (`also_observed` may be null) together with
  // `window_candidates_O`: the candidates of the space no submap holds yet (the sliding window's,
  // ComputeCandidates of its TSDF, in O), those no placed submap observes. Without them the
  // frontier at the edge of the window is missing until the window's next submap arrives, and a
  // set whose submap candidates the window has all seen looks explored (a run once "finished"
  // at 5.5 % coverage so). O(window candidates x submaps per cell) for them.
  FrontierSet Update(const ObservedView* also_observed,
                     std::span<const voxel::VoxelIndex> window_candidates_O = {});

  const std::map<uint32_t, SubmapFrontiers>& submaps() const { return submaps_; }
  // The poses the submaps are placed at (each within the reposition thresholds of the newest).
  std::map<uint32_t, Pose4Dof> placed_poses() const;
  const voxel::SpatialIndex& spatial_index() const { return index_; }

 private:
  // No placed submap observes the candidate.
  static constexpr uint32_t kNoWitness = std::numeric_limits<uint32_t>::max();
  // Not searched yet (only while an Update re-places submaps).
  static constexpr uint32_t kPending = kNoWitness - 1;
  struct Entry {
    voxel::VoxelIndex voxel;
    std::vector<uint32_t> owners;  // sorted; empty: the slot is free
    uint32_t bucket_slot = 0;      // its position in its cell's bucket
  };
  // A candidate in its cell's bucket, with one placed submap that observes it, its witness.
  struct Member {
    uint32_t slot = 0;  // in entries_
    uint32_t witness = kNoWitness;
  };
  struct Placement {
    Pose4Dof T_O_M;
    Transform T_M_O;                          // its inverse, for voxel lookups
    std::vector<voxel::VoxelIndex> voxels_O;  // its candidates at that pose, IndexLess, distinct
  };
  struct Observer {
    uint32_t id = 0;
    const Placement* placement = nullptr;
    ObservedMask::Lookup observed;
    bool moved = false;  // re-placed by the Update under way
  };

  // Places the submap: its candidates at that pose into the hash, the index and their cells'
  // buckets. With `search`, the candidates already there that had no witness and that it
  // observes get it as theirs, and its new candidates get one searched among the placed
  // submaps; without, its new candidates are left kPending for Rewitness.
  void Place(uint32_t id, const Pose4Dof& T_O_M, bool search);
  // Removes the submap's candidates (those it alone owns) and its index entry. Candidates it was
  // the witness of keep its id, for Rewitness.
  void Unplace(uint32_t id);
  // Makes the submap (placed at p, in the index) the witness of the candidates in its index
  // cells that had none and that it observes.
  void WitnessBy(uint32_t id, const Placement& p);
  // After the `moved` submaps were unplaced and placed again (none searching): every candidate
  // in `cells` (their cells before and after, and those of their new candidates) that is
  // kPending or whose witness moved gets one searched among all placed submaps, and one that
  // had none is tested against the moved submaps only (no other can have started observing it).
  void Rewitness(const std::vector<uint32_t>& moved, std::vector<voxel::CellIndex> cells);
  // The placed submaps the index lists at c_O, in id order, flagged if in `moved` (sorted).
  std::vector<Observer> ObserversAt(const Eigen::Vector3d& c_O,
                                    const std::vector<uint32_t>& moved = {}) const;
  // The first of them observing c_O, or kNoWitness; nearest in id to the candidate's first owner
  // first (submaps made one after the other overlap most), `moved_only` testing only those.
  uint32_t FirstWitness(std::vector<Observer>& observers, const Eigen::Vector3d& c_O,
                        uint32_t owner, bool moved_only = false);
  // Some placed submap observes the voxel of O.
  bool ObservedByASubmap(const voxel::VoxelIndex& v_O) const;

  FrontierTrackerConfig config_;
  voxel::Grid grid_;
  voxel::SpatialIndex index_;
  std::map<uint32_t, SubmapFrontiers> submaps_;
  Eigen::AlignedBox3d bounds_;
  std::map<uint32_t, Placement> placed_;
  std::map<uint32_t, Pose4Dof> newest_poses_;
  // The candidates (the spatial hash: voxel -> slot in entries_, slots reused through
  // free_slots_ so that copies of the tracker stay valid), and their slots by spatial-index
  // cell: a placement visits the cells of its submap.
  std::vector<Entry> entries_;
  std::vector<uint32_t> free_slots_;
  std::unordered_map<voxel::VoxelIndex, uint32_t, voxel::IndexHash> slot_of_;
  std::unordered_map<voxel::CellIndex, std::vector<Member>, voxel::IndexHash> buckets_;
  // Entries no placed submap observes (those without a witness).
  std::unordered_set<voxel::VoxelIndex, voxel::IndexHash> unobserved_;
  std::vector<voxel::CellIndex> pending_cells_;  // of the kPending candidates
  uint64_t rechecked_ = 0;
};

}  // namespace glocal::frontiers
