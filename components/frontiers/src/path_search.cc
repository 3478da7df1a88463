#include "glocal/frontiers/path_search.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <sstream>
#include <string>
#include <tuple>
#include <unordered_map>
#include <utility>

#include <Eigen/Geometry>

#include "glocal/voxel/grid.h"

namespace glocal::frontiers {
namespace {

constexpr uint32_t kNoRecord = std::numeric_limits<uint32_t>::max();
constexpr double kInfinity = std::numeric_limits<double>::infinity();

uint64_t VertexKey(uint32_t submap_id, uint32_t vertex) {
  return (static_cast<uint64_t>(submap_id) << 32) | vertex;
}

Eigen::AlignedBox3d BoxAround(const Eigen::Vector3d& p, double half_extent_m) {
  const Eigen::Vector3d h = Eigen::Vector3d::Constant(half_extent_m);
  return {p - h, p + h};
}

// "3 m", "1.25 m": shortest round-trip form.
std::string Metres(double value) {
  std::ostringstream s;
  s << value << " m";
  return s.str();
}

Eigen::Vector3i CellOf(const Eigen::Vector3d& p, double cell_m) {
  return (p / cell_m).array().floor().cast<int32_t>().matrix();
}

}  // namespace

void PathSearchConfig::Validate(ConfigErrors& e) const {
  const auto positive = [&e](std::string_view field, double value) {
    e.Check(std::isfinite(value) && value > 0.0, field, value, "must be finite and > 0");
  };
  positive("robot_radius_m", robot_radius_m);
  e.Check(std::isfinite(start_radius_m) && start_radius_m > 0.0 && start_radius_m <= robot_radius_m,
          "start_radius_m", start_radius_m,
          "must be > 0 and <= robot_radius_m (" + std::to_string(robot_radius_m) + ")");
  positive("start_max_distance_m", start_max_distance_m);
  positive("linking_max_distance_m", linking_max_distance_m);
  positive("goal_reach_distance_m", goal_reach_distance_m);
  e.Check(std::isfinite(avoid_radius_m) && avoid_radius_m >= 0.0, "avoid_radius_m", avoid_radius_m,
          "must be finite and >= 0");
  const auto at_least_one = [&e](std::string_view field, int32_t value) {
    e.Check(value >= 1, field, value, "must be >= 1");
  };
  at_least_one("max_start_vertices", max_start_vertices);
  at_least_one("linking_num_nearest", linking_num_nearest);
  at_least_one("linking_max_submaps", linking_max_submaps);
  at_least_one("linking_max_links", linking_max_links);
  at_least_one("goal_max_checks", goal_max_checks);
  e.Check(std::isfinite(goal_check_spacing_m) && goal_check_spacing_m >= 0.0,
          "goal_check_spacing_m", goal_check_spacing_m, "must be finite and >= 0");
  at_least_one("max_iterations", max_iterations);
}

SkeletonLookup SkeletonsIn(const std::map<uint32_t, SkeletonGraph>& skeletons) {
  return [&skeletons](uint32_t id) -> const SkeletonGraph* {
    const auto it = skeletons.find(id);
    return it == skeletons.end() ? nullptr : &it->second;
  };
}

Result<std::vector<Eigen::Vector3d>> ToOdometry(const GlobalPath& path,
                                                const std::map<uint32_t, Pose4Dof>& poses) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(path.waypoints.size());
  for (size_t i = 0; i < path.waypoints.size(); ++i) {
    const AnchoredPoint& w = path.waypoints[i];
    const auto pose = poses.find(w.submap_id);
    if (pose == poses.end()) {
      return Error{"waypoint " + std::to_string(i) + " is anchored in submap " +
                   std::to_string(w.submap_id) + ", which has no pose"};
    }
    out.push_back(pose->second * w.p_M);
  }
  return out;
}

// The state of one search: nodes are created as they are met.
class PathSearch::Search {
 public:
  Search(const PathSearch& owner, const Eigen::Vector3d& start_O, std::span<const GoalRegion> goals,
         std::span<const Eigen::Vector3d> avoid_O)
      : owner_(owner), config_(owner.config_), start_O_(start_O), goals_(goals), avoid_O_(avoid_O) {
    for (const Eigen::Vector3d& a : avoid_O_) {
      if (!a.allFinite()) Die("PathSearch: a point to avoid is not finite");
    }
  }

  // Settles up to max_goals goals (at least 1), closest first.
  ClosestGoals Run(size_t max_goals) {
    if (goals_.empty()) return Fail(PathFailure::kNoGoals, "no goal regions were given");
    if (!start_O_.allFinite()) Die("PathSearch: the start is not finite");
    PrepareGoals();
    // The start is a node like any other, so its links enter the heap with f = g + h (the
    // original gave start vertices f = h).
    records_.push_back({Kind::kStart, 0, 0, start_O_});
    for (uint32_t i = 0; i < goals_.size(); ++i)
      records_.push_back({Kind::kGoal, 0, i, Eigen::Vector3d::Zero()});
    Relax(kStartRecord, 0.0, kNoRecord, start_O_);

    while (!open_.empty()) {
      const Entry entry = open_.top();
      open_.pop();
      if (records_[entry.record].closed) continue;  // a stale entry of a relaxed node
      records_[entry.record].closed = true;
      // A settled goal is optimal (consistent heuristic): no later node can reach it cheaper,
      // and goals settle in order of path length (their f is their g).
      if (records_[entry.record].kind == Kind::kGoal) {
        settled_goals_.push_back(entry.record);
        if (settled_goals_.size() >= max_goals) return Succeed();
        continue;
      }
      if (stats_.expanded >= static_cast<size_t>(config_.max_iterations)) {
        if (!settled_goals_.empty()) return Succeed();
        return Fail(PathFailure::kIterationLimit,
                    "no goal settled within " + std::to_string(config_.max_iterations) +
                        " expansions (" + std::to_string(records_.size()) + " nodes met)");
      }
      ++stats_.expanded;
      if (records_[entry.record].kind == Kind::kStart) {
        if (!ExpandStart()) return StartFailure();
      } else {
        ExpandVertex(entry.record);
        ReachGoals(entry.record);
      }
    }
    if (!settled_goals_.empty()) return Succeed();
    return Fail(PathFailure::kNoPath,
                "no goal is reachable: searched " + std::to_string(stats_.expanded - 1) +
                    " vertices of " + std::to_string(submaps_met_) + " submaps from " +
                    std::to_string(stats_.start_vertices) + " start vertices");
  }

 private:
  enum class Kind : uint8_t { kStart, kGoal, kVertex };
  static constexpr uint32_t kStartRecord = 0;

  struct Record {
    Kind kind;
    uint32_t submap_id;  // kVertex
    uint32_t index;      // kVertex: the skeleton vertex; kGoal: the goal region
    Eigen::Vector3d p_O =
        Eigen::Vector3d::Zero();  // kGoal: the point it was reached at (set by Relax)
    double g = kInfinity;
    double h = 0.0;
    uint32_t parent = kNoRecord;
    bool closed = false;
    bool avoided = false;  // kVertex: within avoid_radius_m of a point to avoid
  };

  struct Entry {
    double f;
    uint32_t record;
    // Ties go to the node met first, so the order never depends on anything but the input.
    bool operator>(const Entry& other) const {
      return std::tie(f, record) > std::tie(other.f, other.record);
    }
  };

  struct Submap {
    const SkeletonGraph* graph = nullptr;  // nullptr: the submap has no skeleton
    Transform T_O_M;
    Transform T_M_O;
  };

  struct GoalPoint {
    uint32_t goal;
    uint32_t point;
  };

  // The goal points in a grid of cells of the reach distance, and each goal's bounding sphere.
  void PrepareGoals() {
    const double cell = config_.goal_reach_distance_m;
    for (uint32_t g = 0; g < goals_.size(); ++g) {
      const std::span<const Eigen::Vector3d> points = goals_[g].points_O;
      if (points.empty())
        Die("PathSearch: goal " + std::to_string(goals_[g].id) + " has no points");
      Eigen::AlignedBox3d box;
      for (uint32_t i = 0; i < points.size(); ++i) {
        if (!points[i].allFinite()) Die("PathSearch: a goal point is not finite");
        box.extend(points[i]);
        goal_cells_[CellOf(points[i], cell)].push_back({g, i});
      }
      const Eigen::Vector3d centre = box.center();
      double radius = 0.0;
      for (const Eigen::Vector3d& p : points) radius = std::max(radius, (p - centre).norm());
      spheres_.emplace_back(centre, radius);
    }
  }

  // Distance to the nearest goal's bounding sphere: 1-Lipschitz and at most any goal edge's
  // cost, hence consistent.
  double Heuristic(const Eigen::Vector3d& p_O) const {
    double h = kInfinity;
    for (const auto& [centre, radius] : spheres_) {
      h = std::min(h, std::max(0.0, (p_O - centre).norm() - radius));
    }
    return h;
  }

  // Poses are read once per submap and search: one search sees one consistent pose table.
  const Submap* SubmapFor(uint32_t id) {
    auto [it, inserted] = submaps_.try_emplace(id);
    Submap& submap = it->second;
    if (!inserted) return submap.graph ? &submap : nullptr;
    submap.graph = owner_.skeletons_(id);
    if (submap.graph == nullptr) return nullptr;
    const auto pose = owner_.poses_.find(id);
    if (pose == owner_.poses_.end()) {
      Die("PathSearch: submap " + std::to_string(id) + " has a skeleton but no pose");
    }
    if (!config_.verify_skeleton_edges && submap.graph->robot_radius_m() < config_.robot_radius_m) {
      Die("PathSearch: the skeleton of submap " + std::to_string(id) + " was built for radius " +
          Metres(submap.graph->robot_radius_m()) + ", below the search's " +
          Metres(config_.robot_radius_m));
    }
    submap.T_O_M = pose->second.ToTransform();
    submap.T_M_O = submap.T_O_M.inverse(Eigen::Isometry);
    ++submaps_met_;
    return &submap;
  }

  uint32_t VertexRecord(uint32_t submap_id, const Submap& submap, uint32_t vertex) {
    const auto [it, inserted] = record_of_.try_emplace(VertexKey(submap_id, vertex),
                                                       static_cast<uint32_t>(records_.size()));
    if (inserted) {
      // Every comparison is made in O (the original's goal edge used the vertex in M).
      const Eigen::Vector3d p_O = submap.T_O_M * submap.graph->vertex(vertex).p_M;
      records_.push_back({Kind::kVertex, submap_id, vertex, p_O});
      records_.back().h = Heuristic(p_O);
      records_.back().avoided = Avoided(p_O);
    }
    return it->second;
  }

  bool Avoided(const Eigen::Vector3d& p_O) const {
    const double r2 = config_.avoid_radius_m * config_.avoid_radius_m;
    return std::any_of(avoid_O_.begin(), avoid_O_.end(),
                       [&](const Eigen::Vector3d& a) { return (a - p_O).squaredNorm() <= r2; });
  }

  // Replaces the node's cost only if the new one is smaller (the original kept the larger). A
  // vertex to avoid never enters the open set.
  void Relax(uint32_t record, double g, uint32_t parent, const Eigen::Vector3d& goal_point_O) {
    Record& r = records_[record];
    if (r.closed || r.avoided || !(g < r.g)) return;
    r.g = g;
    r.parent = parent;
    if (r.kind == Kind::kGoal) r.p_O = goal_point_O;
    open_.push({g + r.h, record});
  }
  void Relax(uint32_t record, double g, uint32_t parent) {
    Relax(record, g, parent, Eigen::Vector3d::Zero());
  }

  bool Traversable(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O, double radius_m) {
    ++stats_.view_checks;
    return owner_.view_.SegmentTraversable(a_O, b_O, radius_m);
  }

  bool ExpandStart() {
    const double d = config_.start_max_distance_m;
    std::vector<std::tuple<double, uint32_t, uint32_t>> candidates;  // distance, submap, vertex
    for (uint32_t id : owner_.index_.SubmapsInBox(BoxAround(start_O_, d))) {
      const Submap* submap = SubmapFor(id);
      if (submap == nullptr) continue;
      const SkeletonGraph& graph = *submap->graph;
      for (uint32_t v : graph.VerticesWithin(submap->T_M_O * start_O_, d)) {
        candidates.emplace_back((submap->T_O_M * graph.vertex(v).p_M - start_O_).norm(), id, v);
      }
    }
    // Nearest first, so the cap keeps the closest reachable vertices; ties by submap and index.
    std::sort(candidates.begin(), candidates.end());
    start_candidates_ = candidates.size();
    for (const auto& [distance, id, v] : candidates) {
      if (stats_.start_vertices == static_cast<size_t>(config_.max_start_vertices)) break;
      const uint32_t record = VertexRecord(id, submaps_.at(id), v);
      if (records_[record].avoided ||
          !Traversable(start_O_, records_[record].p_O, config_.start_radius_m)) {
        continue;
      }
      Relax(record, distance, kStartRecord);
      ++stats_.start_vertices;
    }
    return stats_.start_vertices > 0;
  }

  void ExpandVertex(uint32_t from) {
    const uint32_t own_id = records_[from].submap_id;
    const Eigen::Vector3d p_O = records_[from].p_O;
    const double g = records_[from].g;
    const Submap& own = submaps_.at(own_id);
    for (const SkeletonEdge& e : own.graph->Neighbours(records_[from].index)) {
      const uint32_t to = VertexRecord(own_id, own, e.to);
      // A settled node cannot improve, so it costs no view check.
      if (records_[to].closed) continue;
      if (config_.verify_skeleton_edges &&
          !Traversable(p_O, records_[to].p_O, config_.robot_radius_m)) {
        continue;
      }
      Relax(to, g + e.length_m, from);
    }

    // Every expanded vertex links, not only those of degree <= 3 as in the original: these
    // skeletons are dense, and overlapping submaps hold parallel copies of the same corridor.
    const double reach = config_.linking_max_distance_m;
    int32_t submaps_tried = 0;
    int32_t links = 0;
    for (uint32_t id : owner_.index_.SubmapsInBox(BoxAround(p_O, reach))) {
      if (id == own_id) continue;
      const Submap* other = SubmapFor(id);
      if (other == nullptr) continue;
      if (submaps_tried++ == config_.linking_max_submaps) break;
      for (uint32_t v : other->graph->VerticesWithin(
               other->T_M_O * p_O, reach, static_cast<size_t>(config_.linking_num_nearest))) {
        const uint32_t to = VertexRecord(id, *other, v);
        const Eigen::Vector3d q_O = records_[to].p_O;
        const double g_to = g + (q_O - p_O).norm();
        // A link that cannot lower the vertex's cost costs no view check either: where
        // submaps overlap, their copies of a corridor are mostly reached more cheaply already.
        if (records_[to].closed || records_[to].avoided || !(g_to < records_[to].g)) continue;
        if (!Traversable(p_O, q_O, config_.robot_radius_m)) continue;
        Relax(to, g_to, from);
        ++stats_.links;
        if (++links == config_.linking_max_links) return;
      }
    }
  }

  void ReachGoals(uint32_t from) {
    const Eigen::Vector3d p_O = records_[from].p_O;
    const double g = records_[from].g;
    const double reach = config_.goal_reach_distance_m;
    std::vector<std::tuple<uint32_t, double, uint32_t>> near;  // goal, distance, point
    const Eigen::Vector3i lo = CellOf(p_O - Eigen::Vector3d::Constant(reach), reach);
    const Eigen::Vector3i hi = CellOf(p_O + Eigen::Vector3d::Constant(reach), reach);
    for (int32_t z = lo.z(); z <= hi.z(); ++z) {
      for (int32_t y = lo.y(); y <= hi.y(); ++y) {
        for (int32_t x = lo.x(); x <= hi.x(); ++x) {
          const auto it = goal_cells_.find(Eigen::Vector3i(x, y, z));
          if (it == goal_cells_.end()) continue;
          for (const GoalPoint& gp : it->second) {
            if (records_[1 + gp.goal].closed) continue;
            const double d = (goals_[gp.goal].points_O[gp.point] - p_O).norm();
            if (d <= reach) near.emplace_back(gp.goal, d, gp.point);
          }
        }
      }
    }
    // Per goal, nearest points first: the first visible one is the cheapest edge to the goal.
    // A point this close to one already found hidden is skipped: hidden points come in clumps
    // (a wall corner hides the near end of a frontier), and trying only the nearest few once
    // declared a frontier unreachable that its 6th to 30th nearest points showed to vertices on
    // the way to it (maze, moderate drift, seed 1: the mission ended at 92 % coverage).
    std::sort(near.begin(), near.end());
    const double spacing_sq = config_.goal_check_spacing_m * config_.goal_check_spacing_m;
    std::vector<Eigen::Vector3d> hidden;
    for (size_t i = 0; i < near.size();) {
      const uint32_t goal = std::get<0>(near[i]);
      hidden.clear();
      bool done = false;  // reached, or no nearer point is left to lower its cost
      for (; i < near.size() && std::get<0>(near[i]) == goal; ++i) {
        if (done || hidden.size() == static_cast<size_t>(config_.goal_max_checks)) continue;
        // This point and the farther ones cannot lower the goal's cost: no check needed.
        const double g_goal = g + std::get<1>(near[i]);
        if (!(g_goal < records_[1 + goal].g)) {
          done = true;
          continue;
        }
        const Eigen::Vector3d& q_O = goals_[goal].points_O[std::get<2>(near[i])];
        if (std::any_of(hidden.begin(), hidden.end(), [&](const Eigen::Vector3d& h) {
              return (h - q_O).squaredNorm() < spacing_sq;
            })) {
          continue;
        }
        ++stats_.view_checks;
        if (owner_.view_.Visible(p_O, q_O)) {
          Relax(1 + goal, g_goal, from, q_O);
          done = true;
        } else {
          hidden.push_back(q_O);
        }
      }
    }
  }

  GlobalPath PathTo(uint32_t goal_record) const {
    std::vector<uint32_t> chain;
    for (uint32_t r = records_[goal_record].parent; r != kStartRecord; r = records_[r].parent) {
      chain.push_back(r);
    }
    std::reverse(chain.begin(), chain.end());
    GlobalPath path;
    path.start_O = start_O_;
    for (uint32_t r : chain) {
      const Submap& submap = submaps_.at(records_[r].submap_id);
      path.waypoints.push_back(
          {records_[r].submap_id, submap.graph->vertex(records_[r].index).p_M});
    }
    // The goal point follows the last vertex's submap, so a correction keeps their relation.
    const Record& last = records_[chain.back()];
    path.waypoints.push_back(
        {last.submap_id, submaps_.at(last.submap_id).T_M_O * records_[goal_record].p_O});
    path.goal_id = goals_[records_[goal_record].index].id;
    path.length_m = records_[goal_record].g;
    return path;
  }

  // From one settled goal to another through their deepest common ancestor in the tree of
  // parents.
  double TreeDistance(uint32_t a, uint32_t b) const {
    std::vector<uint32_t> above_a;
    for (uint32_t r = a; r != kNoRecord; r = records_[r].parent) above_a.push_back(r);
    std::sort(above_a.begin(), above_a.end());
    uint32_t common = b;
    while (!std::binary_search(above_a.begin(), above_a.end(), common)) {
      common = records_[common].parent;
    }
    return records_[a].g + records_[b].g - 2.0 * records_[common].g;
  }

  ClosestGoals Succeed() const {
    ClosestGoals result;
    for (uint32_t r : settled_goals_) result.paths.push_back(PathTo(r));
    const size_t n = settled_goals_.size();
    result.tree_distance_m.assign(n, std::vector<double>(n, 0.0));
    for (size_t i = 0; i < n; ++i) {
      for (size_t j = i + 1; j < n; ++j) {
        const double d = TreeDistance(settled_goals_[i], settled_goals_[j]);
        result.tree_distance_m[i][j] = d;
        result.tree_distance_m[j][i] = d;
      }
    }
    result.stats = stats_;
    return result;
  }

  ClosestGoals StartFailure() {
    return Fail(PathFailure::kNoStartVertex,
                "no skeleton vertex within " + Metres(config_.start_max_distance_m) +
                    " of the start is reachable by a traversable straight segment (" +
                    std::to_string(start_candidates_) + " vertices of " +
                    std::to_string(submaps_met_) + " submaps checked)");
  }

  ClosestGoals Fail(PathFailure failure, std::string reason) {
    ClosestGoals result;
    result.failure = failure;
    result.reason = std::move(reason);
    result.stats = stats_;
    return result;
  }

  const PathSearch& owner_;
  const PathSearchConfig& config_;
  const Eigen::Vector3d start_O_;
  const std::span<const GoalRegion> goals_;
  const std::span<const Eigen::Vector3d> avoid_O_;

  // Record 0 is the start, records 1..goals the goal regions, then vertices as they are met.
  std::vector<Record> records_;
  std::unordered_map<uint64_t, uint32_t> record_of_;  // lookups only, never iterated
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open_;
  std::map<uint32_t, Submap> submaps_;
  std::map<Eigen::Vector3i, std::vector<GoalPoint>, decltype(&voxel::IndexLess)> goal_cells_{
      &voxel::IndexLess};
  std::vector<std::pair<Eigen::Vector3d, double>> spheres_;
  std::vector<uint32_t> settled_goals_;  // records, in the order they settled
  size_t submaps_met_ = 0;
  size_t start_candidates_ = 0;
  PathSearchStats stats_;
};

namespace {

PathSearchResult Closest(ClosestGoals goals) {
  PathSearchResult result;
  if (!goals.paths.empty()) result.path = std::move(goals.paths.front());
  result.failure = goals.failure;
  result.reason = std::move(goals.reason);
  result.stats = goals.stats;
  return result;
}

}  // namespace

PathSearch::PathSearch(const PathSearchConfig& config, SkeletonLookup skeletons,
                       const std::map<uint32_t, Pose4Dof>& poses, const voxel::SpatialIndex& index,
                       const TraversabilityView& view)
    : config_(config), skeletons_(std::move(skeletons)), poses_(poses), index_(index), view_(view) {
  const ConfigErrors errors = ValidateConfig(config_, "path_search");
  if (!errors.ok()) Die("invalid PathSearchConfig:\n" + errors.ToString());
  if (!skeletons_) Die("PathSearch: no skeleton lookup");
}

PathSearchResult PathSearch::FindPath(const Eigen::Vector3d& start_O, const GoalRegion& goal,
                                      std::span<const Eigen::Vector3d> avoid_O) const {
  return Closest(Search(*this, start_O, std::span<const GoalRegion>(&goal, 1), avoid_O).Run(1));
}

PathSearchResult PathSearch::FindClosestGoal(const Eigen::Vector3d& start_O,
                                             std::span<const GoalRegion> goals,
                                             std::span<const Eigen::Vector3d> avoid_O) const {
  return Closest(Search(*this, start_O, goals, avoid_O).Run(1));
}

ClosestGoals PathSearch::FindClosestGoals(const Eigen::Vector3d& start_O,
                                          std::span<const GoalRegion> goals, size_t max_goals,
                                          std::span<const Eigen::Vector3d> avoid_O) const {
  if (max_goals == 0) Die("PathSearch::FindClosestGoals: max_goals must be >= 1");
  return Search(*this, start_O, goals, avoid_O).Run(max_goals);
}

}  // namespace glocal::frontiers
