#pragma once

// The local planner (paper §"Local Planner", reference §6): RH-RRT*, a receding-horizon graph of
// viewpoints sampled in the sliding window around the robot, each worth the unknown volume it
// would see (GainFunction), connected by straight edges a ball of the robot's radius can fly.
// The robot flies to the child of the root with the best global normalized value (Active3D).
//
// Differences from the original, all on purpose:
//   - Sampling is seeded (glocal::Rng) and throttled (samples_per_step per Expand call); the
//     original drew one std::rand sample per loop iteration, unseeded.
//   - Termination compares unknown volume (voxels * voxel_size^3) with termination_gain_m3; the
//     original's absolute 300 voxels changed meaning with the voxel size.
//   - Values are computed for the whole tree in O(|V|) (root-path sums top-down, subtree maxima
//     bottom-up) instead of a recursive walk per viewpoint, and a rewiring candidate is scored
//     against its subtree's concave hull (below) instead of walking the root path and the
//     subtree once per candidate.
//   - Every edge must pass the collision update, the one just flown included (the original kept
//     it unchecked for backtracking; here safety wins: an edge the window now sees blocked is
//     not flown back along).
//   - Every viewpoint may have at most max_neighbors edges (the original capped only the new
//     viewpoint's, so an early viewpoint could collect any number).
//
// Value (reference §6.4). Along the active tree, G(u) is the sum of the gains on the path from
// the root to u (the root excluded, u included) and C(u) the sum of its edge lengths;
// value(v) = max over the nodes u of v's subtree of G(u) / C(u): how much unknown volume per
// metre the best tour through v collects. Rewiring makes each viewpoint in turn pick the
// neighbour outside its own subtree (no loops) as its active edge that maximises its value, in
// index order, sweep after sweep, until a sweep changes nothing or max_rewiring_iterations
// sweeps ran. With v's parent n, value(v) = max_u (A + x_u) / (B + y_u) where A = G(n) + g(v),
// B = C(n) + c(n, v) and (y_u, x_u) = (cost, gain) from v (exclusive) down to u; that is the
// steepest slope from (-B, -A) to the points (y_u, x_u), attained on the rising part of their
// upper convex hull, so each candidate costs O(hull) once the hull is built.
//
// Complexity, with s_v = |subtree(v)|, k the degree and h_v the hull size (h_v <= s_v, usually a
// handful): one sweep costs O(sum_v (s_v log s_v + k h_v)) and sum_v s_v = sum_u depth(u); the
// original paid O(sum_v k (depth(v) + s_v)) per sweep with a visited set per evaluation. Values:
// O(|V|). Expand: per sample a linear nearest scan O(|V|), ~log2(length / (voxel / 2)) segment
// checks to find how far the steering ray gets, and up to max_neighbors segment checks plus one
// gain call for an accepted viewpoint. UpdateCollisions: one segment check per edge and O(|V| +
// |E| log |E|) bookkeeping. Nearest-neighbour search is a linear scan: the minimum spacing
// bounds the graph within the sampling range (a few hundred viewpoints in a 3 m tall maze), and
// a scan is cheap beside a sample's segment checks. Measured: a random 300-viewpoint graph with
// up to 30 edges each converges from its first-neighbour tree in 12 sweeps (~10 ms); with ten
// more viewpoints and re-rated gains, from the converged tree in 6 sweeps (~7 ms).
//
// Determinism: one Rng stream per planner (seed, "local_planner"); every loop runs in index or
// adjacency order; nothing depends on hash order. The same seed and the same calls on the same
// maps give the same graph and the same decisions.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "glocal/common/config.h"
#include "glocal/common/random.h"
#include "glocal/planning/gain.h"
#include "glocal/planning/map_query.h"

namespace glocal::planning {

// A viewpoint's index in its graph. Indices are dense and only change when viewpoints are
// removed (ViewpointGraph::RemoveEdges compacts them, keeping their order).
using ViewpointId = uint32_t;
inline constexpr ViewpointId kNoViewpoint = std::numeric_limits<ViewpointId>::max();

struct Viewpoint {
  Eigen::Vector3d position_O = Eigen::Vector3d::Zero();
  double yaw = 0.0;          // rad, the yaw its gain was computed for
  double gain_voxels = 0.0;  // >= 0
};

struct Neighbor {
  ViewpointId id = kNoViewpoint;
  double cost_m = 0.0;  // the edge's length
};

struct GraphEdge {
  ViewpointId a = kNoViewpoint;  // a < b
  ViewpointId b = kNoViewpoint;
  double cost_m = 0.0;
};

struct RewiringStats {
  int32_t sweeps = 0;      // sweeps run, the last (unchanged) one included
  int32_t switches = 0;    // active edges changed
  bool converged = false;  // the last sweep changed nothing
};

// The undirected viewpoint graph and its active tree (each viewpoint but the root has one
// active edge, its parent; the active edges form a spanning tree rooted at the root). Every
// viewpoint is connected to the root at all times. Edge costs are Euclidean lengths.
class ViewpointGraph {
 public:
  explicit ViewpointGraph(const Viewpoint& root);

  // Adds a viewpoint with edges to the given viewpoints (at least one, distinct, none at the
  // same position); its active edge is the one to neighbours[0].
  ViewpointId Add(const Viewpoint& viewpoint, std::span<const ViewpointId> neighbours);
  void SetGain(ViewpointId id, double gain_voxels, double yaw);

  size_t size() const { return viewpoints_.size(); }
  ViewpointId root() const { return root_; }
  const Viewpoint& viewpoint(ViewpointId id) const { return viewpoints_.at(id); }
  // In the order the edges were added.
  std::span<const Neighbor> neighbors(ViewpointId id) const { return adjacency_.at(id); }
  bool HasEdge(ViewpointId a, ViewpointId b) const;
  // Every edge once, ordered by a, then by a's adjacency order.
  std::vector<GraphEdge> Edges() const;
  // The active edge's other end (kNoViewpoint for the root).
  ViewpointId parent(ViewpointId id) const { return parent_.at(id); }

  // value(v) for every viewpoint under the current active tree (see the file comment); the
  // root's entry is the best of its children's (0 without children). O(|V|).
  std::vector<double> Values() const;
  // The root's child with the highest value (ties: lowest index), none without children.
  std::optional<ViewpointId> BestRootChild(std::span<const double> values) const;

  // Rewires the active tree (file comment): at most max_sweeps sweeps (0: leave it as it is).
  RewiringStats Optimize(int32_t max_sweeps);

  // Makes `id` the root by reversing the active edges on its path to the old root, so the
  // tree stays a tree and keeps every other active edge.
  void Reroot(ViewpointId id);

  // Removes every edge (a < b) for which remove(a, b) holds (each asked once, in Edges() order),
  // then every viewpoint no longer connected to the root. Active edges whose path to the root
  // survived are kept; the other viewpoints get theirs by breadth-first search from those.
  // Returns the new index of every old viewpoint (kNoViewpoint if removed).
  std::vector<ViewpointId> RemoveEdges(
      const std::function<bool(ViewpointId a, ViewpointId b)>& remove);

 private:
  void CheckId(ViewpointId id, const char* what) const;
  // Viewpoints in breadth-first order along the active tree, the root first.
  std::vector<ViewpointId> TreeOrder(const std::vector<std::vector<ViewpointId>>& children) const;
  std::vector<std::vector<ViewpointId>> Children() const;

  std::vector<Viewpoint> viewpoints_;
  std::vector<std::vector<Neighbor>> adjacency_;
  std::vector<ViewpointId> parent_;
  std::vector<double> parent_cost_m_;
  ViewpointId root_ = 0;
};

struct LocalPlannerConfig {
  // Samples steer towards points drawn uniformly on the sphere of this radius around the root
  // (as the original); viewpoints and edges farther than this from the root are dropped.
  double sampling_range_m = 7.0;
  double min_edge_length_m = 1.0;
  double max_edge_length_m = 3.0;
  double min_viewpoint_distance_m = 1.0;
  int32_t max_neighbors = 30;
  // Radius every edge clears (maze 0.9 m, tunnels 1.3 m). Our checks are stricter than the
  // original's `d > r` on surface distances by up to 0.3 m (voxel::queries.h: voxel-centre
  // distances, plus half a voxel diagonal), so 0.9 m here is about its 1.1 m; at 1.1 m the maze's
  // 2.5 m corridors are closed.
  double robot_radius_m = 0.9;
  double path_cropping_m = 0.3;  // a blocked steering ray ends this far before where it stops
  // Steering rays and edges climb or descend at most this steeply: the lidar sees little above
  // the horizon ahead, and collision checks do not count the unknown space inside a ball
  // (MapQuery), so a steep climb would fly into a ceiling not seen yet. Samples drawn steeper
  // are flattened to this elevation; steeper links to other viewpoints are not made. 90: no
  // limit.
  double max_edge_elevation_deg = 15.0;
  int32_t max_rewiring_iterations = 100;
  // Local planning is exhausted when no viewpoint sees more unknown volume than this. 2.4 m^3 is
  // the original's 300 voxels at its 0.2 m voxels.
  double termination_gain_m3 = 2.4;
  // Samples per Expand call. The node expands once per 0.1 s step: 10 is 100 samples per
  // second of sim time, where the original drew as many as its loop could.
  int32_t samples_per_step = 10;
  // Threads that recompute the viewpoints' gains (UpdateGains) side by side; the gains do not
  // depend on it.
  int32_t gain_threads = 2;

  template <class V>
  void VisitFields(V& v) {
    v("sampling_range_m", sampling_range_m,
      "samples steer towards a sphere of this radius around the robot; farther viewpoints are "
      "dropped");
    v("min_edge_length_m", min_edge_length_m, "shortest edge");
    v("max_edge_length_m", max_edge_length_m, "longest edge (and longest steering step)");
    v("min_viewpoint_distance_m", min_viewpoint_distance_m,
      "viewpoints are at least this far apart");
    v("max_neighbors", max_neighbors, "most edges per viewpoint");
    v("robot_radius_m", robot_radius_m, "radius every edge clears in the sliding window");
    v("max_edge_elevation_deg", max_edge_elevation_deg,
      "steering rays and edges climb or descend at most this steeply (90: no limit)");
    v("path_cropping_m", path_cropping_m,
      "a blocked steering ray ends this far before its last traversable point");
    v("max_rewiring_iterations", max_rewiring_iterations,
      "most rewiring sweeps per decision (0: keep the tree as built)");
    v("termination_gain_m3", termination_gain_m3,
      "local planning is exhausted when no viewpoint sees more unknown volume than this");
    v("samples_per_step", samples_per_step, "samples drawn per Expand call");
    v("gain_threads", gain_threads,
      "threads recomputing gains after the map changed (results do not depend on it)");
  }
  void Validate(ConfigErrors& e) const;
};

struct LocalTarget {
  ViewpointId id = kNoViewpoint;
  Eigen::Vector3d position_O = Eigen::Vector3d::Zero();
  double yaw = 0.0;
  double value = 0.0;        // gain voxels per metre of the best tour through it
  double gain_voxels = 0.0;  // its own gain
  // It is the viewpoint the robot came from (the previous root): the caller may want to
  // expand longer before reversing (the original's reconsideration time).
  bool backtracks = false;
};

// Since construction (Reset keeps them).
struct LocalPlannerStats {
  uint64_t samples_drawn = 0;
  uint64_t samples_accepted = 0;
  RewiringStats last_rewiring;  // of the last NextTarget
};

class LocalPlanner {
 public:
  // The config must be valid (aborts otherwise).
  LocalPlanner(const LocalPlannerConfig& config, uint64_t seed);

  // Clears the graph; the root is the robot at p_O with the given yaw. Every other call needs
  // a Reset first (aborts otherwise).
  void Reset(const Eigen::Vector3d& p_O, double yaw);

  // Draws samples_per_step samples. For each: a point g drawn on the sampling sphere around
  // the root; the viewpoint o nearest to g; a step from o towards g of at most
  // max_edge_length_m, ending path_cropping_m before the last point the robot's ball reaches in
  // the map if the step plus the cropping margin is blocked; rejected if shorter than
  // min_edge_length_m, nearer than min_viewpoint_distance_m to a viewpoint or farther than
  // sampling_range_m from the root. The new viewpoint is connected to its nearest viewpoints
  // (at most max_neighbors tried, each with fewer than max_neighbors edges) at distances in
  // [min_edge_length_m, max_edge_length_m] along traversable segments, and rejected if none
  // succeeds; it gets its gain and yaw from `gain` (the hint: the root's yaw).
  void Expand(const MapQuery& map, const GainFunction& gain);

  // Recomputes every viewpoint's gain and yaw but the root's (after the map changed), calling
  // `gain` from gain_threads threads at once.
  void UpdateGains(const GainFunction& gain);

  // Removes every edge with an end farther than sampling_range_m from the root or no longer
  // traversable in the map, then the viewpoints no longer connected to the root; the active
  // edges re-form a tree (ViewpointGraph::RemoveEdges).
  void UpdateCollisions(const MapQuery& map);

  // Rewires the tree and returns the root's child with the best value, or none if the root has
  // no neighbour.
  std::optional<LocalTarget> NextTarget();

  // Commits to a neighbour of the root (aborts otherwise), normally NextTarget's: it becomes
  // the root. Call it when the robot sets off (as the original) or on arrival; sampling centres
  // on the root either way. The new root's gain becomes 0: the robot is there and sees it (the
  // root never counts in values or termination anyway). It keeps that 0 after the robot moves
  // on, until UpdateGains recomputes it from the map, which by then records what was seen from
  // there: a visited viewpoint is worth what the map says is still unknown around it, not zero
  // forever (the original zeroed the executed edge's viewpoints for one cycle, then recomputed
  // them too).
  void Advance(ViewpointId target);

  // No viewpoint's gain volume (gain_voxels * voxel_size_m^3) exceeds termination_gain_m3
  // (beyond rounding). True for a graph of the root alone, so expand before asking.
  bool Exhausted(double voxel_size_m) const;

  const ViewpointGraph& graph() const;
  const LocalPlannerStats& stats() const { return stats_; }
  const LocalPlannerConfig& config() const { return config_; }

 private:
  // Whether the sample was accepted.
  bool Sample(ViewpointGraph& graph, const MapQuery& map, const GainFunction& gain);
  ViewpointGraph& MutableGraph();

  LocalPlannerConfig config_;
  Rng rng_;
  std::optional<ViewpointGraph> graph_;
  ViewpointId previous_root_ = kNoViewpoint;
  LocalPlannerStats stats_;
};

}  // namespace glocal::planning
