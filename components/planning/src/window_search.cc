#include "glocal/planning/window_search.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <string>
#include <unordered_map>

#include "glocal/common/config.h"
#include "glocal/common/result.h"
#include "glocal/voxel/grid.h"

namespace glocal::planning {

namespace {

// The search runs on every second voxel centre: a corridor of the maze (2.5 m) still has three
// nodes across that clear 0.6 m, and a 3-D search around a wall expands an eighth of the nodes.
constexpr int32_t kLatticeStep = 2;

struct Node {
  double g = std::numeric_limits<double>::infinity();
  voxel::VoxelIndex parent = voxel::VoxelIndex::Zero();  // every node's but the start's
  bool closed = false;
};

struct Entry {
  double f = 0.0;
  uint64_t seq = 0;  // push order: ties pop first-pushed first
  voxel::VoxelIndex v = voxel::VoxelIndex::Zero();
  std::optional<size_t> goal;  // set: the virtual arrival at this goal, reached from v
  double g = 0.0;
  bool operator>(const Entry& o) const { return f != o.f ? f > o.f : seq > o.seq; }
};

}  // namespace

DetourSearch FindDetour(const MapQuery& map, const Eigen::Vector3d& start_O,
                        std::span<const DetourGoal> goals, const DetourParams& params) {
  if (!(params.radius_m > 0.0) || !(params.comfort_m >= params.radius_m) ||
      !(params.reach_m > 0.0) || params.max_expansions < 1) {
    Die("FindDetour: radius " + ConfigErrors::Describe(params.radius_m) + ", comfort " +
        ConfigErrors::Describe(params.comfort_m) + ", reach " +
        ConfigErrors::Describe(params.reach_m) + ", max_expansions " +
        std::to_string(params.max_expansions) +
        " (want radius > 0, comfort >= radius, reach > 0, max_expansions >= 1)");
  }
  for (const DetourGoal& goal : goals) {
    if (!goal.p_O.allFinite() || !std::isfinite(goal.cost_after_m) || goal.cost_after_m < 0.0) {
      Die("FindDetour: a goal's position or cost_after_m " +
          ConfigErrors::Describe(goal.cost_after_m) + " is not finite and >= 0");
    }
  }
  DetourSearch search;
  if (goals.empty()) return search;
  const voxel::Grid& grid = map.grid();
  const auto heuristic = [&](const Eigen::Vector3d& p) {
    double h = std::numeric_limits<double>::infinity();
    for (const DetourGoal& goal : goals) {
      h = std::min(h, std::max(0.0, (p - goal.p_O).norm() - params.reach_m) + goal.cost_after_m);
    }
    return h;
  };
  // Lattice node k sits at the centre of voxel start + kLatticeStep * k.
  const voxel::VoxelIndex start_voxel = grid.VoxelOf(start_O);
  const auto position = [&](const voxel::VoxelIndex& k) {
    return grid.Center(start_voxel + kLatticeStep * k);
  };
  // A node's clearance, none unless the window observed it and a ball of radius_m there is free
  // by the same check the path's segments will pass.
  const auto clearance = [&](const voxel::VoxelIndex& k) -> std::optional<double> {
    const Eigen::Vector3d p = position(k);
    const std::optional<double> d = map.WindowDistance(p);
    if (!d || *d < params.radius_m || !map.SphereTraversable(p, params.radius_m)) {
      return std::nullopt;
    }
    return d;
  };

  std::unordered_map<voxel::VoxelIndex, Node, voxel::IndexHash> nodes;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  uint64_t seq = 0;
  const voxel::VoxelIndex start = voxel::VoxelIndex::Zero();
  nodes[start].g = 0.0;
  open.push({heuristic(start_O), seq++, start, std::nullopt, 0.0});
  std::optional<std::pair<voxel::VoxelIndex, size_t>> found;
  while (!open.empty()) {
    const Entry e = open.top();
    open.pop();
    if (e.goal) {
      found = {e.v, *e.goal};
      break;
    }
    Node& node = nodes[e.v];
    if (node.closed || e.g > node.g) continue;
    node.closed = true;
    if (++search.expansions > static_cast<uint64_t>(params.max_expansions)) break;
    const Eigen::Vector3d c = e.v == start ? start_O : position(e.v);
    for (size_t j = 0; j < goals.size(); ++j) {
      if ((c - goals[j].p_O).norm() <= params.reach_m) {
        open.push({e.g + goals[j].cost_after_m, seq++, e.v, j, e.g});
      }
    }
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (dx == 0 && dy == 0 && dz == 0) continue;
          const voxel::VoxelIndex n = e.v + voxel::VoxelIndex(dx, dy, dz);
          if (const auto seen = nodes.find(n); seen != nodes.end() && seen->second.closed) {
            continue;  // settled: no lookups
          }
          const std::optional<double> d = clearance(n);
          if (!d) continue;
          const Eigen::Vector3d q = position(n);
          const double penalty = 1.0 + std::max(0.0, params.comfort_m - *d) / params.comfort_m;
          const double g = e.g + (q - c).norm() * penalty;
          Node& next = nodes[n];
          if (g >= next.g) continue;
          next.g = g;
          next.parent = e.v;
          open.push({g + heuristic(q), seq++, n, std::nullopt, g});
        }
      }
    }
  }
  if (!found) return search;

  // The voxel path, start to end, then shortened.
  std::vector<Eigen::Vector3d> path;
  for (voxel::VoxelIndex v = found->first; v != start; v = nodes.at(v).parent) {
    path.push_back(position(v));
  }
  std::reverse(path.begin(), path.end());
  Detour detour;
  detour.goal = found->second;
  Eigen::Vector3d from = start_O;
  size_t i = 0;
  while (i < path.size()) {
    // The farthest point in a straight line; where not even the next one is, the lattice's edge
    // is not flyable and neither is the detour.
    size_t next = path.size();
    for (size_t j = path.size(); j-- > i;) {
      if (map.SegmentTraversable(from, path[j], params.radius_m)) {
        next = j;
        break;
      }
    }
    if (next == path.size()) return search;
    detour.length_m += (path[next] - from).norm();
    detour.points_O.push_back(path[next]);
    from = path[next];
    i = next + 1;
  }
  search.detour = std::move(detour);
  return search;
}

}  // namespace glocal::planning
