#include "glocal/planning/local_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <string_view>
#include <utility>

#include "glocal/common/parallel.h"
#include "glocal/common/result.h"
#include "glocal/common/transform.h"

namespace glocal::planning {
namespace {

// A rewiring switch must beat the current active edge by this relative margin, so rounding
// noise between equal tours never flips edges back and forth.
constexpr double kSwitchMargin = 1e-9;
// Gain volumes equal to the threshold up to rounding do not exceed it.
constexpr double kThresholdTolerance = 1e-9;

// (cost, gain) from a viewpoint (exclusive) down to a node of its subtree.
struct TourPoint {
  double cost = 0.0;
  double gain = 0.0;
};

// > 0: b lies above the line through o and a, seen along increasing cost.
double Cross(const TourPoint& o, const TourPoint& a, const TourPoint& b) {
  return (a.cost - o.cost) * (b.gain - o.gain) - (a.gain - o.gain) * (b.cost - o.cost);
}

// The rising part of the upper convex hull of the points, by increasing cost. Points another
// point dominates (no more gain for no less cost) can never give the best ratio and the best
// slope from a point left of all of them is attained on the upper hull.
void RisingHull(std::vector<TourPoint>& points, std::vector<TourPoint>& hull) {
  std::sort(points.begin(), points.end(), [](const TourPoint& a, const TourPoint& b) {
    return a.cost != b.cost ? a.cost < b.cost : a.gain > b.gain;
  });
  hull.clear();
  double best_gain = -std::numeric_limits<double>::infinity();
  for (const TourPoint& p : points) {
    if (p.gain <= best_gain) continue;
    best_gain = p.gain;
    while (hull.size() >= 2 && Cross(hull[hull.size() - 2], hull.back(), p) >= 0.0) {
      hull.pop_back();
    }
    hull.push_back(p);
  }
}

// max over the hull of (gain_offset + gain) / (cost_offset + cost); cost_offset > 0.
double BestRatio(const std::vector<TourPoint>& hull, double gain_offset, double cost_offset) {
  double best = 0.0;
  for (const TourPoint& p : hull) {
    best = std::max(best, (gain_offset + p.gain) / (cost_offset + p.cost));
  }
  return best;
}

void CheckGain(double gain_voxels, const char* what) {
  if (!std::isfinite(gain_voxels) || gain_voxels < 0.0) {
    Die(std::string(what) + ": gain " + ConfigErrors::Describe(gain_voxels) +
        " is not a finite count >= 0");
  }
}

}  // namespace

ViewpointGraph::ViewpointGraph(const Viewpoint& root)
    : viewpoints_{root}, adjacency_(1), parent_{kNoViewpoint}, parent_cost_m_{0.0} {
  if (!root.position_O.allFinite()) Die("ViewpointGraph: the root's position is not finite");
  CheckGain(root.gain_voxels, "ViewpointGraph root");
}

void ViewpointGraph::CheckId(ViewpointId id, const char* what) const {
  if (id >= viewpoints_.size()) {
    Die(std::string(what) + ": viewpoint " + std::to_string(id) + " does not exist (" +
        std::to_string(viewpoints_.size()) + " viewpoints)");
  }
}

ViewpointId ViewpointGraph::Add(const Viewpoint& viewpoint,
                                std::span<const ViewpointId> neighbours) {
  if (!viewpoint.position_O.allFinite()) Die("ViewpointGraph::Add: position is not finite");
  CheckGain(viewpoint.gain_voxels, "ViewpointGraph::Add");
  if (neighbours.empty()) Die("ViewpointGraph::Add: a viewpoint needs at least one neighbour");
  const auto id = static_cast<ViewpointId>(viewpoints_.size());
  std::vector<Neighbor> own;
  own.reserve(neighbours.size());
  for (const ViewpointId n : neighbours) {
    CheckId(n, "ViewpointGraph::Add");
    if (std::any_of(own.begin(), own.end(), [n](const Neighbor& o) { return o.id == n; })) {
      Die("ViewpointGraph::Add: neighbour " + std::to_string(n) + " listed twice");
    }
    const double cost = (viewpoints_[n].position_O - viewpoint.position_O).norm();
    if (!(cost > 0.0)) {
      Die("ViewpointGraph::Add: the viewpoint coincides with neighbour " + std::to_string(n));
    }
    own.push_back({n, cost});
  }
  for (const Neighbor& n : own) adjacency_[n.id].push_back({id, n.cost_m});
  viewpoints_.push_back(viewpoint);
  parent_.push_back(own.front().id);
  parent_cost_m_.push_back(own.front().cost_m);
  adjacency_.push_back(std::move(own));
  return id;
}

void ViewpointGraph::SetGain(ViewpointId id, double gain_voxels, double yaw) {
  CheckId(id, "ViewpointGraph::SetGain");
  CheckGain(gain_voxels, "ViewpointGraph::SetGain");
  viewpoints_[id].gain_voxels = gain_voxels;
  viewpoints_[id].yaw = yaw;
}

bool ViewpointGraph::HasEdge(ViewpointId a, ViewpointId b) const {
  CheckId(a, "ViewpointGraph::HasEdge");
  CheckId(b, "ViewpointGraph::HasEdge");
  return std::any_of(adjacency_[a].begin(), adjacency_[a].end(),
                     [b](const Neighbor& n) { return n.id == b; });
}

std::vector<GraphEdge> ViewpointGraph::Edges() const {
  std::vector<GraphEdge> edges;
  for (ViewpointId a = 0; a < viewpoints_.size(); ++a) {
    for (const Neighbor& n : adjacency_[a]) {
      if (n.id > a) edges.push_back({a, n.id, n.cost_m});
    }
  }
  return edges;
}

std::vector<std::vector<ViewpointId>> ViewpointGraph::Children() const {
  std::vector<std::vector<ViewpointId>> children(viewpoints_.size());
  for (ViewpointId v = 0; v < viewpoints_.size(); ++v) {
    if (parent_[v] != kNoViewpoint) children[parent_[v]].push_back(v);
  }
  return children;
}

std::vector<ViewpointId> ViewpointGraph::TreeOrder(
    const std::vector<std::vector<ViewpointId>>& children) const {
  std::vector<ViewpointId> order{root_};
  order.reserve(viewpoints_.size());
  for (size_t i = 0; i < order.size(); ++i) {
    const ViewpointId u = order[i];
    order.insert(order.end(), children[u].begin(), children[u].end());
  }
  if (order.size() != viewpoints_.size()) {
    Die("ViewpointGraph: the active edges do not form a tree spanning the graph");
  }
  return order;
}

std::vector<double> ViewpointGraph::Values() const {
  const std::vector<ViewpointId> order = TreeOrder(Children());
  const size_t n = viewpoints_.size();
  std::vector<double> gain(n, 0.0);
  std::vector<double> cost(n, 0.0);
  std::vector<double> value(n, 0.0);
  for (size_t i = 1; i < order.size(); ++i) {
    const ViewpointId v = order[i];
    gain[v] = gain[parent_[v]] + viewpoints_[v].gain_voxels;
    cost[v] = cost[parent_[v]] + parent_cost_m_[v];
    value[v] = gain[v] / cost[v];
  }
  // Children come after their parents in breadth-first order: backwards, every subtree maximum
  // is complete before it is passed up.
  for (size_t i = order.size(); i-- > 1;) {
    const ViewpointId v = order[i];
    value[parent_[v]] = std::max(value[parent_[v]], value[v]);
  }
  return value;
}

std::optional<ViewpointId> ViewpointGraph::BestRootChild(std::span<const double> values) const {
  if (values.size() != viewpoints_.size()) {
    Die("ViewpointGraph::BestRootChild: " + std::to_string(values.size()) + " values for " +
        std::to_string(viewpoints_.size()) + " viewpoints");
  }
  std::optional<ViewpointId> best;
  for (ViewpointId v = 0; v < viewpoints_.size(); ++v) {
    if (parent_[v] == root_ && (!best || values[v] > values[*best])) best = v;
  }
  return best;
}

RewiringStats ViewpointGraph::Optimize(int32_t max_sweeps) {
  if (max_sweeps < 0) Die("ViewpointGraph::Optimize: max_sweeps must be >= 0");
  const size_t n = viewpoints_.size();
  std::vector<std::vector<ViewpointId>> children = Children();
  // Root-path sums G and C, kept exact for the current tree as edges switch.
  std::vector<double> path_gain(n, 0.0);
  std::vector<double> path_cost(n, 0.0);
  {
    const std::vector<ViewpointId> order = TreeOrder(children);
    for (size_t i = 1; i < order.size(); ++i) {
      const ViewpointId v = order[i];
      path_gain[v] = path_gain[parent_[v]] + viewpoints_[v].gain_voxels;
      path_cost[v] = path_cost[parent_[v]] + parent_cost_m_[v];
    }
  }

  struct SubtreeNode {
    ViewpointId id;
    TourPoint from_v;
  };
  std::vector<uint32_t> in_subtree(n, 0);  // == stamp: in the subtree being rewired
  uint32_t stamp = 0;
  std::vector<SubtreeNode> subtree;
  std::vector<TourPoint> points;
  std::vector<TourPoint> hull;

  RewiringStats stats;
  for (int32_t sweep = 0; sweep < max_sweeps; ++sweep) {
    ++stats.sweeps;
    bool changed = false;
    for (ViewpointId v = 0; v < n; ++v) {
      if (v == root_) continue;
      ++stamp;
      subtree.assign(1, {v, {}});
      in_subtree[v] = stamp;
      for (size_t i = 0; i < subtree.size(); ++i) {
        const SubtreeNode u = subtree[i];
        for (const ViewpointId c : children[u.id]) {
          in_subtree[c] = stamp;
          subtree.push_back(
              {c, {u.from_v.cost + parent_cost_m_[c], u.from_v.gain + viewpoints_[c].gain_voxels}});
        }
      }
      points.clear();
      for (const SubtreeNode& s : subtree) points.push_back(s.from_v);
      RisingHull(points, hull);

      const double own_gain = viewpoints_[v].gain_voxels;
      const ViewpointId current = parent_[v];
      ViewpointId best = current;
      double best_cost = parent_cost_m_[v];
      double best_value =
          BestRatio(hull, path_gain[current] + own_gain, path_cost[current] + best_cost);
      for (const Neighbor& nb : adjacency_[v]) {
        // A neighbour in v's own subtree would close a loop.
        if (nb.id == current || in_subtree[nb.id] == stamp) continue;
        const double value =
            BestRatio(hull, path_gain[nb.id] + own_gain, path_cost[nb.id] + nb.cost_m);
        if (value > best_value * (1.0 + kSwitchMargin)) {
          best = nb.id;
          best_cost = nb.cost_m;
          best_value = value;
        }
      }
      if (best == current) continue;

      std::vector<ViewpointId>& siblings = children[current];
      siblings.erase(std::find(siblings.begin(), siblings.end(), v));
      children[best].push_back(v);
      parent_[v] = best;
      parent_cost_m_[v] = best_cost;
      const double gain_offset = path_gain[best] + own_gain;
      const double cost_offset = path_cost[best] + best_cost;
      for (const SubtreeNode& s : subtree) {
        path_gain[s.id] = gain_offset + s.from_v.gain;
        path_cost[s.id] = cost_offset + s.from_v.cost;
      }
      ++stats.switches;
      changed = true;
    }
    if (!changed) {
      stats.converged = true;
      break;
    }
  }
  return stats;
}

void ViewpointGraph::Reroot(ViewpointId id) {
  CheckId(id, "ViewpointGraph::Reroot");
  std::vector<ViewpointId> path{id};
  std::vector<double> costs;
  while (path.back() != root_) {
    costs.push_back(parent_cost_m_[path.back()]);
    path.push_back(parent_[path.back()]);
  }
  for (size_t i = 1; i < path.size(); ++i) {
    parent_[path[i]] = path[i - 1];
    parent_cost_m_[path[i]] = costs[i - 1];
  }
  parent_[id] = kNoViewpoint;
  parent_cost_m_[id] = 0.0;
  root_ = id;
}

std::vector<ViewpointId> ViewpointGraph::RemoveEdges(
    const std::function<bool(ViewpointId a, ViewpointId b)>& remove) {
  const size_t n = viewpoints_.size();
  std::vector<std::pair<ViewpointId, ViewpointId>> removed;
  for (const GraphEdge& e : Edges()) {
    if (remove(e.a, e.b)) removed.emplace_back(e.a, e.b);
  }
  std::sort(removed.begin(), removed.end());
  const auto is_removed = [&removed](ViewpointId a, ViewpointId b) {
    return std::binary_search(removed.begin(), removed.end(),
                              std::make_pair(std::min(a, b), std::max(a, b)));
  };

  // Viewpoints whose whole active path to the root survives keep their active edge.
  std::vector<bool> assigned(n, false);
  std::vector<ViewpointId> queue{root_};
  assigned[root_] = true;
  {
    const std::vector<std::vector<ViewpointId>> children = Children();
    for (size_t i = 0; i < queue.size(); ++i) {
      for (const ViewpointId c : children[queue[i]]) {
        if (!is_removed(queue[i], c)) {
          assigned[c] = true;
          queue.push_back(c);
        }
      }
    }
  }
  for (ViewpointId v = 0; v < n; ++v) {
    std::vector<Neighbor>& adjacency = adjacency_[v];
    adjacency.erase(std::remove_if(adjacency.begin(), adjacency.end(),
                                   [&](const Neighbor& nb) { return is_removed(v, nb.id); }),
                    adjacency.end());
  }
  // Breadth-first from all of them (index order) over the surviving edges: what it reaches is
  // the root's component, and each viewpoint it reaches hangs off the one that found it.
  std::sort(queue.begin(), queue.end());
  for (size_t i = 0; i < queue.size(); ++i) {
    const ViewpointId u = queue[i];
    for (const Neighbor& nb : adjacency_[u]) {
      if (assigned[nb.id]) continue;
      assigned[nb.id] = true;
      parent_[nb.id] = u;
      parent_cost_m_[nb.id] = nb.cost_m;
      queue.push_back(nb.id);
    }
  }

  std::vector<ViewpointId> new_id(n, kNoViewpoint);
  ViewpointId next = 0;
  for (ViewpointId v = 0; v < n; ++v) {
    if (assigned[v]) new_id[v] = next++;
  }
  std::vector<Viewpoint> viewpoints;
  std::vector<std::vector<Neighbor>> adjacency;
  std::vector<ViewpointId> parent;
  std::vector<double> parent_cost;
  viewpoints.reserve(next);
  adjacency.reserve(next);
  parent.reserve(next);
  parent_cost.reserve(next);
  for (ViewpointId v = 0; v < n; ++v) {
    if (!assigned[v]) continue;
    viewpoints.push_back(viewpoints_[v]);
    // Every neighbour of a viewpoint in the root's component is in it too.
    for (Neighbor& nb : adjacency_[v]) nb.id = new_id[nb.id];
    adjacency.push_back(std::move(adjacency_[v]));
    parent.push_back(v == root_ ? kNoViewpoint : new_id[parent_[v]]);
    parent_cost.push_back(v == root_ ? 0.0 : parent_cost_m_[v]);
  }
  viewpoints_ = std::move(viewpoints);
  adjacency_ = std::move(adjacency);
  parent_ = std::move(parent);
  parent_cost_m_ = std::move(parent_cost);
  root_ = new_id[root_];
  return new_id;
}

void LocalPlannerConfig::Validate(ConfigErrors& e) const {
  const auto positive = [&e](std::string_view field, double value) {
    e.Check(std::isfinite(value) && value > 0.0, field, value, "must be finite and > 0");
  };
  positive("sampling_range_m", sampling_range_m);
  positive("min_edge_length_m", min_edge_length_m);
  positive("max_edge_length_m", max_edge_length_m);
  positive("min_viewpoint_distance_m", min_viewpoint_distance_m);
  positive("robot_radius_m", robot_radius_m);
  e.Check(!(max_edge_length_m < min_edge_length_m), "max_edge_length_m", max_edge_length_m,
          "must be >= min_edge_length_m (" + ConfigErrors::Describe(min_edge_length_m) + ")");
  e.Check(std::isfinite(path_cropping_m) && path_cropping_m >= 0.0, "path_cropping_m",
          path_cropping_m, "must be finite and >= 0");
  e.Check(std::isfinite(termination_gain_m3) && termination_gain_m3 >= 0.0, "termination_gain_m3",
          termination_gain_m3, "must be finite and >= 0");
  e.Check(max_neighbors >= 1, "max_neighbors", max_neighbors, "must be >= 1");
  e.Check(max_rewiring_iterations >= 0, "max_rewiring_iterations", max_rewiring_iterations,
          "must be >= 0");
  e.Check(samples_per_step >= 1, "samples_per_step", samples_per_step, "must be >= 1");
  e.Check(gain_threads >= 1 && gain_threads <= 64, "gain_threads", gain_threads,
          "must be in [1, 64]");
  e.Check(std::isfinite(max_edge_elevation_deg) && max_edge_elevation_deg > 0.0 &&
              max_edge_elevation_deg <= 90.0,
          "max_edge_elevation_deg", max_edge_elevation_deg, "must be in (0, 90]");
}

LocalPlanner::LocalPlanner(const LocalPlannerConfig& config, uint64_t seed)
    : config_(config), rng_(seed, "local_planner") {
  const ConfigErrors errors = ValidateConfig(config_);
  if (!errors.ok()) Die("invalid LocalPlannerConfig:\n" + errors.ToString());
}

void LocalPlanner::Reset(const Eigen::Vector3d& p_O, double yaw) {
  graph_.emplace(Viewpoint{p_O, yaw, 0.0});
  previous_root_ = kNoViewpoint;
}

const ViewpointGraph& LocalPlanner::graph() const {
  if (!graph_) Die("LocalPlanner: Reset() must come first");
  return *graph_;
}

ViewpointGraph& LocalPlanner::MutableGraph() {
  if (!graph_) Die("LocalPlanner: Reset() must come first");
  return *graph_;
}

void LocalPlanner::Expand(const MapQuery& map, const GainFunction& gain) {
  ViewpointGraph& graph = MutableGraph();
  for (int32_t i = 0; i < config_.samples_per_step; ++i) {
    if (Sample(graph, map, gain)) ++stats_.samples_accepted;
  }
}

bool LocalPlanner::Sample(ViewpointGraph& graph, const MapQuery& map, const GainFunction& gain) {
  ++stats_.samples_drawn;
  const Eigen::Vector3d centre = graph.viewpoint(graph.root()).position_O;
  const double root_yaw = graph.viewpoint(graph.root()).yaw;

  const double z = rng_.Uniform(-1.0, 1.0);
  const double azimuth = rng_.Uniform(0.0, 2.0 * std::numbers::pi);
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  const Eigen::Vector3d goal =
      centre +
      config_.sampling_range_m * Eigen::Vector3d(r * std::cos(azimuth), r * std::sin(azimuth), z);

  ViewpointId origin = 0;
  double origin_distance2 = std::numeric_limits<double>::infinity();
  for (ViewpointId v = 0; v < graph.size(); ++v) {
    const double d2 = (graph.viewpoint(v).position_O - goal).squaredNorm();
    if (d2 < origin_distance2) {
      origin = v;
      origin_distance2 = d2;
    }
  }
  const Eigen::Vector3d o = graph.viewpoint(origin).position_O;
  const double goal_distance = std::sqrt(origin_distance2);
  if (goal_distance < config_.min_edge_length_m) return false;
  Eigen::Vector3d direction = (goal - o) / goal_distance;
  const double max_climb = std::sin(config_.max_edge_elevation_deg * kDegToRad);
  if (std::abs(direction.z()) > max_climb) {
    const double horizontal = direction.head<2>().norm();
    // Straight up or down: no horizontal direction to flatten towards.
    if (horizontal < 1e-9) return false;
    direction.head<2>() *= std::sqrt(1.0 - max_climb * max_climb) / horizontal;
    direction.z() = std::copysign(max_climb, direction.z());
  }
  const double length = std::min(goal_distance, config_.max_edge_length_m);

  // How far the robot's ball gets along the ray: checking prefixes is all a boolean segment
  // query allows; bisecting to half a voxel is as fine as the map resolves.
  const double reach = length + config_.path_cropping_m;
  double step = length;
  if (!map.SegmentTraversable(o, o + reach * direction, config_.robot_radius_m)) {
    double lo = 0.0;
    double hi = reach;
    const double tolerance = 0.5 * map.grid().voxel_size();
    while (hi - lo > tolerance) {
      const double mid = 0.5 * (lo + hi);
      if (map.SegmentTraversable(o, o + mid * direction, config_.robot_radius_m)) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    step = lo - config_.path_cropping_m;
  }
  if (step < config_.min_edge_length_m) return false;
  const Eigen::Vector3d p = o + step * direction;
  if ((p - centre).norm() > config_.sampling_range_m) return false;

  std::vector<std::pair<double, ViewpointId>> candidates;
  for (ViewpointId v = 0; v < graph.size(); ++v) {
    const Eigen::Vector3d to_v = graph.viewpoint(v).position_O - p;
    const double d = to_v.norm();
    if (d < config_.min_viewpoint_distance_m) return false;
    // Every edge climbs at most as steeply as a steering ray: viewpoints stacked by flat rays
    // were otherwise linked by steep edges, flown up into a ceiling the lidar had not seen (4
    // of 10 maze runs touched the floor or the ceiling so).
    if (d >= config_.min_edge_length_m && d <= config_.max_edge_length_m &&
        std::abs(to_v.z()) <= max_climb * d + 1e-9 &&
        graph.neighbors(v).size() < static_cast<size_t>(config_.max_neighbors)) {
      candidates.emplace_back(d, v);
    }
  }
  std::sort(candidates.begin(), candidates.end());
  if (candidates.size() > static_cast<size_t>(config_.max_neighbors)) {
    candidates.resize(static_cast<size_t>(config_.max_neighbors));
  }
  std::vector<ViewpointId> neighbours;
  for (const auto& [d, v] : candidates) {
    if (map.SegmentTraversable(p, graph.viewpoint(v).position_O, config_.robot_radius_m)) {
      neighbours.push_back(v);
    }
  }
  if (neighbours.empty()) return false;

  const ViewpointGain g = gain(p, root_yaw);
  CheckGain(g.voxels, "LocalPlanner::Expand");
  graph.Add(Viewpoint{p, g.yaw, g.voxels}, neighbours);
  return true;
}

void LocalPlanner::UpdateGains(const GainFunction& gain) {
  ViewpointGraph& graph = MutableGraph();
  const double root_yaw = graph.viewpoint(graph.root()).yaw;
  std::vector<ViewpointGain> gains(graph.size());
  ParallelFor(config_.gain_threads, graph.size(), [&](size_t v) {
    if (v != graph.root()) gains[v] = gain(graph.viewpoint(v).position_O, root_yaw);
  });
  for (ViewpointId v = 0; v < graph.size(); ++v) {
    if (v != graph.root()) graph.SetGain(v, gains[v].voxels, gains[v].yaw);
  }
}

void LocalPlanner::UpdateCollisions(const MapQuery& map) {
  ViewpointGraph& graph = MutableGraph();
  const Eigen::Vector3d centre = graph.viewpoint(graph.root()).position_O;
  const auto out_of_range = [&](ViewpointId v) {
    return (graph.viewpoint(v).position_O - centre).norm() > config_.sampling_range_m;
  };
  const std::vector<ViewpointId> new_id = graph.RemoveEdges([&](ViewpointId a, ViewpointId b) {
    return out_of_range(a) || out_of_range(b) ||
           !map.SegmentTraversable(graph.viewpoint(a).position_O, graph.viewpoint(b).position_O,
                                   config_.robot_radius_m);
  });
  if (previous_root_ != kNoViewpoint) previous_root_ = new_id[previous_root_];
}

std::optional<LocalTarget> LocalPlanner::NextTarget() {
  ViewpointGraph& graph = MutableGraph();
  stats_.last_rewiring = graph.Optimize(config_.max_rewiring_iterations);
  const std::vector<double> values = graph.Values();
  const std::optional<ViewpointId> best = graph.BestRootChild(values);
  if (!best) return std::nullopt;
  const Viewpoint& v = graph.viewpoint(*best);
  return LocalTarget{*best,         v.position_O,  v.yaw,
                     values[*best], v.gain_voxels, *best == previous_root_};
}

void LocalPlanner::Advance(ViewpointId target) {
  ViewpointGraph& graph = MutableGraph();
  if (target >= graph.size() || target == graph.root() || !graph.HasEdge(graph.root(), target)) {
    Die("LocalPlanner::Advance: viewpoint " + std::to_string(target) +
        " is not a neighbour of the root");
  }
  previous_root_ = graph.root();
  graph.Reroot(target);
  graph.SetGain(target, 0.0, graph.viewpoint(target).yaw);
}

bool LocalPlanner::Exhausted(double voxel_size_m) const {
  if (!std::isfinite(voxel_size_m) || voxel_size_m <= 0.0) {
    Die("LocalPlanner::Exhausted: voxel size " + ConfigErrors::Describe(voxel_size_m) +
        " is not finite and > 0");
  }
  const ViewpointGraph& g = graph();
  const double voxel_volume = voxel_size_m * voxel_size_m * voxel_size_m;
  const double threshold = config_.termination_gain_m3 * (1.0 + kThresholdTolerance);
  for (ViewpointId v = 0; v < g.size(); ++v) {
    if (v != g.root() && g.viewpoint(v).gain_voxels * voxel_volume > threshold) return false;
  }
  return true;
}

}  // namespace glocal::planning
