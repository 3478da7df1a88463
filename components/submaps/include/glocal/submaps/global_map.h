#pragma once

// The global map (paper §"Global Map", §"Local Area"): the collection of finished submaps, their
// spatial index, the pose graph that bends them, loop closures verified before they enter it,
// and the local area merged from the submaps around the sliding window. One owner calls
// everything (the submaps node's worker thread); nothing here is thread-safe, except that a
// pose-graph solve runs on a thread of its own (StartOptimization / FinishOptimization) on a copy
// of the graph while the owner goes on adding submaps and closures.

#include <cstdint>
#include <deque>
#include <future>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "glocal/common/config.h"
#include "glocal/common/result.h"
#include "glocal/common/time.h"
#include "glocal/common/transform.h"
#include "glocal/submaps/local_area.h"
#include "glocal/submaps/loop_closure.h"
#include "glocal/submaps/pose_graph.h"
#include "glocal/submaps/submap_data.h"
#include "glocal/submaps/submap_query.h"
#include "glocal/voxel/spatial_index.h"

namespace glocal::submaps {

struct GlobalMapConfig {
  voxel::LayerConfig layer;  // must equal the sliding window's
  SubmapProcessingConfig processing;
  voxel::SpatialIndexConfig spatial_index;
  PoseGraphConfig pose_graph;
  LoopClosureConfig loop_closure;
  LocalAreaConfig local_area;
  // Place recognition reports closures ~12 s late; one whose newer stamp is not yet covered by
  // a submap waits this long for it before it is dropped.
  double loop_closure_wait_s = 30.0;

  template <class V>
  void VisitFields(V& v) {
    v("layer", layer, "voxel grid of the submaps (the sliding window's)");
    v("processing", processing, "what is computed once per submap on arrival");
    v("spatial_index", spatial_index, "coarse grid of submap ids in the odometry frame");
    v("pose_graph", pose_graph, "4-DoF pose graph and its solver");
    v("loop_closure", loop_closure, "loop-closure refinement (GICP) and verification");
    v("local_area", local_area, "the submaps merged around the sliding window");
    v("loop_closure_wait_s", loop_closure_wait_s,
      "a closure newer than the newest submap waits this long (sim time) for its submap");
  }
  void Validate(ConfigErrors& e) const;
};

// What became of a loop closure. `error` is empty when it entered the graph.
struct LoopClosureReport {
  SimTime stamp_a;
  SimTime stamp_b;
  std::optional<uint32_t> id_a;
  std::optional<uint32_t> id_b;
  std::optional<Pose4Dof> T_a_b_measured;  // mapped to the submaps, before refinement
  std::optional<RefinedClosure> refined;
  std::string error;  // why it was rejected
  bool accepted() const { return error.empty(); }
};

struct GlobalMapStats {
  uint64_t submaps = 0;
  uint64_t loop_closures_received = 0;
  uint64_t loop_closures_accepted = 0;
  uint64_t loop_closures_rejected = 0;
  uint64_t loop_closures_expired = 0;  // their submap never came within loop_closure_wait_s
  uint64_t optimizations = 0;
  uint64_t rehashed = 0;  // submaps re-inserted in the spatial index after moving
  double processing_s = 0.0;
  double optimization_s = 0.0;  // wall time of the solves (on their worker thread)
  double adopt_s = 0.0;         // waiting for solves and applying their results
  double local_area_s = 0.0;
  nlohmann::json ToJson() const;
};

class GlobalMap {
 public:
  // The config must be valid (ValidateConfig); an invalid one aborts with its errors.
  explicit GlobalMap(const GlobalMapConfig& config);
  // Waits for a running solve.
  ~GlobalMap();
  GlobalMap(const GlobalMap&) = delete;
  GlobalMap& operator=(const GlobalMap&) = delete;

  // A restarted process: the persisted submaps (any order) and pose graph (if one was written)
  // give back the map as it was when they were written, with its waiting closures. Submaps
  // newer than the pose graph are added as they arrived. needs_optimization() says whether the
  // restored graph has nodes or closures that no adopted solve has seen.
  static Result<std::unique_ptr<GlobalMap>> Restore(const GlobalMapConfig& config,
                                                    std::vector<voxel::Submap> submaps,
                                                    const std::optional<PoseGraphState>& state);

  // Processes (ESDF, isosurface, ...) and adds a finished submap: a pose-graph node at its
  // odometry pose, the spatial index, registration pairs with the submaps it overlaps. Ids must
  // increase. Closures waiting for this submap are tried.
  Status AddSubmap(voxel::Submap submap);
  Status AddProcessedSubmap(ProcessedSubmap submap);

  // Maps a closure to submaps by time, refines it with GICP, gates it against the current
  // estimate and adds it to the graph; or says why not. A closure whose newer stamp lies beyond
  // the newest submap waits (report: none yet) and is tried again as submaps arrive.
  std::optional<LoopClosureReport> AddLoopClosure(const LoopClosureInput& closure);
  // Reports of waiting closures decided since the last call (accepted, rejected or expired at
  // `now`).
  std::vector<LoopClosureReport> TakeDecidedClosures(SimTime now);

  // Optimizes the pose graph and applies the result robocentrically (the newest submap keeps
  // its odometry pose); moved submaps are re-indexed. The same as StartOptimization followed by
  // FinishOptimization.
  OptimizeResult Optimize();

  // A solve in the background: StartOptimization copies the pose graph (with its registration
  // pairs) and solves the copy on a worker thread; submaps and closures keep arriving in the
  // meantime. FinishOptimization waits for it and adopts the result (PoseGraph::Adopt: submaps
  // added during the solve are chained on the new estimates), then re-indexes and updates the
  // registration pairs. Which inputs a solve gets depends only on when these are called, so a
  // caller that calls them at fixed (simulated) times gets the same map every run.
  // StartOptimization aborts if a solve is running; FinishOptimization if none is.
  void StartOptimization();
  OptimizeResult FinishOptimization();
  bool solving() const { return solve_.valid(); }
  // A submap or an accepted closure arrived since the last solve started (also after a restore
  // that added submaps newer than the persisted pose graph).
  bool needs_optimization() const { return changed_; }

  // Brings the local area to the submaps around the sliding window's blocks (in O).
  Result<LocalAreaUpdate> UpdateLocalArea(std::span<const voxel::BlockIndex> window_blocks_O);

  // T_O_M of every submap in the current odometry frame, and its version: the pose graph's,
  // which increases with every new node and optimization and is persisted with the graph.
  const std::map<uint32_t, Pose4Dof>& poses() const { return poses_; }
  uint64_t pose_version() const { return graph_.version(); }
  const std::map<uint32_t, ProcessedSubmap>& submaps() const { return submaps_; }
  const voxel::SpatialIndex& spatial_index() const { return index_; }
  const PoseGraph& pose_graph() const { return graph_; }
  const LocalArea& local_area() const { return local_area_; }
  // The paper's "No Local Area" alternative: the same questions asked of the submaps directly.
  SubmapQuery DirectQuery() const;
  // What to persist: the pose graph as it is (the last adopted solve's estimates, nodes added
  // since chained on them, every accepted closure) and the closures waiting for their submap.
  // Submaps added after it was taken are persisted as submap files; Restore adds them again,
  // chained as they were. A solve running meanwhile is not in it: the restored map solves again.
  PoseGraphState State() const;
  const GlobalMapStats& stats() const { return stats_; }
  size_t waiting_closures() const { return waiting_.size(); }

 private:
  std::optional<LoopClosureReport> TryLoopClosure(const LoopClosureInput& closure);
  void SetPoses(std::map<uint32_t, Pose4Dof> poses);
  Status UpdateRegistrationPairs();
  double PathLengthM(uint32_t id_a, uint32_t id_b) const;

  GlobalMapConfig config_;
  std::map<uint32_t, ProcessedSubmap> submaps_;  // node addresses stay put (the graph keeps them)
  voxel::SpatialIndex index_;
  PoseGraph graph_;
  LocalArea local_area_;
  std::map<uint32_t, Pose4Dof> poses_;
  std::deque<LoopClosureInput> waiting_;
  std::vector<LoopClosureReport> decided_;
  GlobalMapStats stats_;
  bool changed_ = false;
  struct Solved {
    PoseGraph graph;
    OptimizeResult result;
    double wall_s = 0.0;
  };
  std::future<Solved> solve_;
};

}  // namespace glocal::submaps
