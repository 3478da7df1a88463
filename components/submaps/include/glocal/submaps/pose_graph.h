#pragma once

// The global map's 4-DoF pose graph (paper §"Global Map", reference §3.1-3.4): one node per
// finished submap with its pose T_I_M in the graph frame I (the odometry frame at the first
// submap, whose node is fixed), odometry edges between consecutive submaps, loop-closure edges
// and surface-registration edges between overlapping submaps, solved with Ceres.
//
// Differences from the original (reference §12): registration points are sampled once per
// problem build, never per Evaluate; registration matches a point only where the surface
// normals agree (registration_cost.h); every registration point and every loop closure has a
// robust loss, so one wrong closure does not bend the whole map; the solver is single-threaded
// and iteration-limited by default, so the same graph always gives the same estimates bit for
// bit (the time cap is only a safety net, and hitting it is reported because it breaks that).

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "glocal/common/config.h"
#include "glocal/common/result.h"
#include "glocal/common/transform.h"
#include "glocal/submaps/pose_graph_state.h"
#include "glocal/submaps/submap_data.h"

namespace glocal::submaps {

struct PoseGraphRegistrationConfig {
  bool enabled = true;
  // Points per directed pair: sampling_ratio of the reference submap's isosurface points (the
  // original's 0.04), at most max_points_per_edge, taken evenly from those that fall inside the
  // reading submap's observed bounds (grown by overlap_margin_m) at the current estimates.
  double sampling_ratio = 0.04;
  int32_t max_points_per_edge = 1000;
  double overlap_margin_m = 0.6;
  // Per-point robust loss on the TSDF residual (metres).
  std::string robust_loss = "huber";  // huber | cauchy
  double robust_loss_scale_m = 0.1;
  // A point corresponds only where the reading's TSDF gradient is within acos(this) of the
  // point's normal: the other side of a wall thinner than the truncation band is no match.
  double min_normal_cos = 0.5;
  // A directed pair with fewer sampled points in the reading submap's observed TSDF (at the
  // estimates when the problem is built) gets no residual block.
  int32_t min_correspondences = 20;
  // Surface registration only for pairs with a submap among the newest window_submaps (0: every
  // pair): its points dominate a solve's cost, so this bounds the cost by the window instead of
  // the mission. A pair of older submaps (and, in the registration-free pre-optimization, every
  // pair) instead keeps the relative pose it has when the problem is built, as a relative-pose
  // edge with frozen_information: registration aligned it while it was new, and every submap
  // still moves, so a revisit or a loop closure bends the whole chain without undoing that.
  int32_t window_submaps = 15;
  std::vector<double> frozen_information = {100.0, 100.0, 100.0, 100.0};

  template <class V>
  void VisitFields(V& v) {
    v("enabled", enabled, "add surface-registration edges between overlapping submaps");
    v("sampling_ratio", sampling_ratio,
      "points per directed pair as a fraction of the reference submap's isosurface points");
    v("max_points_per_edge", max_points_per_edge, "cap on the points per directed pair");
    v("overlap_margin_m", overlap_margin_m,
      "points are sampled inside the reading submap's observed bounds grown by this");
    v("robust_loss", robust_loss, "per-point robust loss: huber | cauchy");
    v("robust_loss_scale_m", robust_loss_scale_m, "scale of the per-point robust loss");
    v("min_normal_cos", min_normal_cos,
      "cosine between the point's normal and the reading's TSDF gradient needed to match");
    v("min_correspondences", min_correspondences,
      "a directed pair needs this many points with a TSDF correspondence to count");
    v("window_submaps", window_submaps,
      "register only pairs with a submap among the newest this many (0: all pairs)");
    v("frozen_information", frozen_information,
      "information diagonal (x, y, z, yaw) keeping an older pair's relative pose");
  }
  void Validate(ConfigErrors& e) const;
};

struct PoseGraphSolverConfig {
  // The deterministic limit; a solve that reaches it is reported as kMaxIterations.
  int32_t max_iterations = 50;
  // Safety cap on one solve's wall time in realtime runs; reaching it is reported (kTimeCap):
  // the result then depends on the machine's speed. The submaps node lifts it in lockstep runs,
  // where the clock waits for the solve.
  double max_time_s = 4.0;
  // Ceres evaluates residuals and Jacobians in parallel above 1; 1 keeps results bit for bit.
  int32_t num_threads = 1;
  // A solve ends when a step changes the cost by less than this fraction. Ceres' default, 1e-6,
  // ran the maze bench's windowed solve 7 more iterations along flat directions (steps of a few
  // cm that changed the cost by 4e-5 of it).
  double function_tolerance = 1e-4;
  double parameter_tolerance = 1e-8;
  double gradient_tolerance = 1e-10;
  std::string linear_solver = "sparse_normal_cholesky";  // sparse_normal_cholesky | sparse_schur

  template <class V>
  void VisitFields(V& v) {
    v("max_iterations", max_iterations, "Levenberg-Marquardt iterations per solve");
    v("max_time_s", max_time_s,
      "safety cap on the wall time of one solve in realtime runs (none in lockstep runs)");
    v("num_threads", num_threads, "Ceres threads (1: deterministic)");
    v("function_tolerance", function_tolerance, "relative cost change that ends a solve");
    v("parameter_tolerance", parameter_tolerance, "relative step size that ends a solve");
    v("gradient_tolerance", gradient_tolerance, "max-norm of the gradient that ends a solve");
    v("linear_solver", linear_solver, "sparse_normal_cholesky | sparse_schur");
  }
  void Validate(ConfigErrors& e) const;
};

struct PoseGraphConfig {
  // Diagonals of the information matrices of (x, y, z, yaw) errors, 1/m^2 and 1/rad^2.
  std::vector<double> odometry_information = {50.0, 50.0, 100.0, 100.0};
  // Loop-closure edges carry their own information; this is the default callers give them (the
  // maze's; the tunnels mission uses 200, 200, 200, 100).
  std::vector<double> loop_closure_information = {100.0, 100.0, 200.0, 200.0};
  // Cauchy loss on each loop closure's whitened residual, in standard deviations.
  double loop_closure_loss_scale_sigmas = 3.0;
  // Solve without registration edges first when loop closures arrived (see Optimize), with a
  // stricter Cauchy scale: without registration only the odometry edges can outvote a wrong
  // closure, and they are soft.
  bool pre_optimize_new_loop_closures = true;
  double pre_optimization_loss_scale_sigmas = 1.0;
  PoseGraphRegistrationConfig registration;
  PoseGraphSolverConfig solver;

  template <class V>
  void VisitFields(V& v) {
    v("odometry_information", odometry_information,
      "information diagonal of odometry edges: x, y, z (1/m^2), yaw (1/rad^2)");
    v("loop_closure_information", loop_closure_information,
      "default information diagonal of loop closures: x, y, z (1/m^2), yaw (1/rad^2)");
    v("loop_closure_loss_scale_sigmas", loop_closure_loss_scale_sigmas,
      "Cauchy loss scale on loop-closure residuals, in standard deviations");
    v("pre_optimize_new_loop_closures", pre_optimize_new_loop_closures,
      "when loop closures arrived, solve without registration edges first (escapes "
      "registration local minima)");
    v("pre_optimization_loss_scale_sigmas", pre_optimization_loss_scale_sigmas,
      "Cauchy loss scale on loop-closure residuals in the pre-optimization, in standard "
      "deviations");
    v("registration", registration, "surface-registration edges");
    v("solver", solver, "Ceres solver limits");
  }
  void Validate(ConfigErrors& e) const;

  Eigen::Matrix4d OdometryInformation() const;
  Eigen::Matrix4d LoopClosureInformation() const;
};

enum class Termination {
  kConverged,          // a Ceres tolerance was reached
  kMaxIterations,      // solver.max_iterations reached (deterministic)
  kTimeCap,            // solver.max_time_s reached (not deterministic)
  kFailed,             // Ceres failed; the estimates were left unchanged
  kNothingToOptimize,  // fewer than two nodes
};
std::string_view ToString(Termination termination);

// Residual blocks of one problem build.
struct EdgeCounts {
  int32_t odometry = 0;
  int32_t loop_closures = 0;
  int32_t registration_pairs = 0;    // pairs of SetRegistrationPairs registered (in the window)
  int32_t registration_blocks = 0;   // directed pairs with a residual block (two per pair at most)
  int32_t registration_skipped = 0;  // directed pairs below min_correspondences
  int64_t registration_points = 0;   // residuals of the registration blocks
  int32_t frozen_pairs = 0;  // pairs kept at their relative pose (registration.window_submaps)
  bool operator==(const EdgeCounts&) const = default;
};

// One Ceres solve.
struct SolveReport {
  Termination termination = Termination::kNothingToOptimize;
  int32_t iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double build_time_s = 0.0;  // building the problem: sampling registration points (wall clock)
  double solve_time_s = 0.0;  // Ceres' total time (wall clock)
  std::string message;        // Ceres' reason for stopping
  EdgeCounts edges;
};

struct OptimizeResult {
  // The main solve (with registration edges).
  Termination termination = Termination::kNothingToOptimize;
  int32_t iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double build_time_s = 0.0;  // all problem builds of this call (wall clock)
  double solve_time_s = 0.0;  // all solves of this call, including the pre-optimization
  std::string message;
  EdgeCounts edges;
  // The registration-free solve run first when loop closures arrived since the last
  // optimization.
  std::optional<SolveReport> pre_optimization;
  uint64_t version = 0;  // the graph's version after the call
};

// Not thread-safe: one owner calls everything (the global map's worker thread).
class PoseGraph {
 public:
  // The config must be valid (ValidateConfig); an invalid one aborts with its errors.
  explicit PoseGraph(const PoseGraphConfig& config);

  // Adds a node for the submap at its odometry pose T_O_M. The graph keeps a pointer to the
  // submap (its TSDF and isosurface feed the registration edges): the caller owns it and must
  // keep it alive and at the same address for the graph's lifetime (std::map<uint32_t,
  // ProcessedSubmap> values qualify; a growing std::vector does not). Ids must increase.
  // The first node defines the graph frame I (T_I_M = T_O_M) and is held fixed; a later one
  // starts at T_I_prev * (T_O_prev^-1 * T_O_new) and gets the odometry edge measuring
  // T_O_prev^-1 * T_O_new from the previous node.
  Status AddSubmap(const ProcessedSubmap& submap);

  // Rejected (with the reason) for unknown or equal ids, non-finite values and an information
  // matrix that is not symmetric positive definite. No gating: the caller verifies closures.
  Status AddLoopClosure(const RelativePoseEdge& edge);

  // The overlapping submap pairs (from the caller's spatial index); each gives two directed
  // registration edges, a -> b and b -> a. Replaces the previous list; order and duplicates do
  // not matter. Rejected, keeping the old list, if an id is unknown or a pair repeats an id.
  Status SetRegistrationPairs(std::vector<std::pair<uint32_t, uint32_t>> pairs);

  // Builds the problem (nodes by id, odometry edges by id, loop closures by arrival, registration
  // pairs sorted; registration points are sampled at the current estimates), solves it and
  // stores the estimates (unless Ceres failed). If loop closures arrived since the last
  // optimization (and pre_optimize_new_loop_closures), a solve without registration edges runs
  // first (every overlapping pair frozen at its current relative pose instead, see
  // registration.window_submaps) and the full solve starts from its result: surface
  // registration only pulls within its truncation band, so a large correction from a closure
  // would otherwise be held back by registration local minima (as the original does). That
  // pre-solve uses the stricter pre_optimization_loss_scale_sigmas: a wrong closure of
  // 3 m / 30 deg must not be cheaper to satisfy than to reject, and registration cannot undo a
  // bent map afterwards (see pose_graph_test.cc).
  OptimizeResult Optimize();

  // Takes the estimates of `solved`, a copy of this graph optimized while this one went on
  // (the global map's solve runs on a worker thread): its nodes and loop closures must be a
  // prefix of this graph's. Nodes added since are chained on the adopted estimates as AddSubmap
  // would have chained them (T_I_prev * odometry step), so the result equals stopping intake,
  // optimizing and adding them again. The version increases once.
  Status Adopt(const PoseGraph& solved);

  // T_I_M of every node, by id.
  std::map<uint32_t, Pose4Dof> Estimates() const;
  // Robocentric write-back: PosesInOdometry(State()).
  std::map<uint32_t, Pose4Dof> PosesInOdometry() const;

  PoseGraphState State() const;
  // A graph that behaves like the one whose State() this is, over the same submaps (looked up
  // by id; the same lifetime rule as AddSubmap): the same next Optimize, bit for bit, including
  // whether it starts with the pre-optimization (the state counts the optimized closures).
  // Registration pairs are not part of the state: set them again.
  static Result<PoseGraph> Restore(const PoseGraphConfig& config, const PoseGraphState& state,
                                   const std::map<uint32_t, const ProcessedSubmap*>& submaps_by_id);

  // Increases with every change of the estimates (a new node, an optimization, a restore keeps
  // the saved one).
  uint64_t version() const { return version_; }
  size_t num_nodes() const { return nodes_.size(); }
  size_t num_loop_closures() const { return loop_closures_.size(); }
  size_t num_registration_pairs() const { return registration_pairs_.size(); }
  // Residual blocks of the last problem built by Optimize.
  const EdgeCounts& edge_counts() const { return edge_counts_; }
  const PoseGraphConfig& config() const { return config_; }

 private:
  struct Node {
    const ProcessedSubmap* submap = nullptr;
    Pose4Dof T_O_M_odometry;
    Pose4Dof T_I_M;
  };
  Status CheckLoopClosure(const RelativePoseEdge& edge) const;
  // Registration pairs with a submap id >= `registered_from` get registration edges, the others
  // frozen relative-pose edges (none at all if registration is disabled).
  SolveReport Solve(std::map<uint32_t, std::array<double, 4>>& parameters, uint32_t registered_from,
                    double loop_closure_loss_scale) const;

  PoseGraphConfig config_;
  std::map<uint32_t, Node> nodes_;
  std::vector<RelativePoseEdge> loop_closures_;
  size_t loop_closures_optimized_ = 0;  // loop_closures_[0, this) were in an optimization
  size_t nodes_optimized_ = 0;          // the first this many nodes were in an optimization
  std::vector<std::pair<uint32_t, uint32_t>> registration_pairs_;  // sorted, a < b
  uint64_t version_ = 0;
  EdgeCounts edge_counts_;
};

}  // namespace glocal::submaps
