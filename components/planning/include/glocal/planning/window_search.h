#pragma once

// A way around what blocks a global path, found in the sliding window (issue 7, beyond the
// paper). A global path's waypoints are skeleton vertices anchored to submaps; a submap that the
// pose graph leaves off by a metre puts them inside a wall of the drift-free window, and every
// path the frontier service finds through that place is blocked the same way (maze, moderate
// drift, seed 8: waypoints 0.0-0.4 m from the true walls, 78 replans between 430 s and 810 s,
// and the run ended at 88 % coverage with every frontier beyond that place given up). The window
// knows where the corridor is: FindDetour searches it for a way to the path's waypoints.
//
// A* over the centres of every second voxel along each axis (a lattice through the start's voxel,
// 26-connected) that the window observed at least radius_m from every obstacle
// (MapQuery::WindowDistance and SphereTraversable), from the start to any node within reach_m of
// a goal. An edge costs its length, times 1 + (comfort_m - clearance) / comfort_m at
// a node that clears less than comfort_m (the centre of a corridor is preferred). Reaching goal j
// costs its cost_after_m more (the path's length on from it, so a later waypoint in reach wins
// over an earlier one); the heuristic, the distance to a goal's reach plus its cost_after_m at
// the lowest, is admissible. The voxel path is shortened by straight segments that the window
// sees free at radius_m (MapQuery::SegmentTraversable); a path with a leg that is not (an edge
// of the lattice clipping a corner) is no detour. Deterministic: ties pop in push order,
// neighbours are visited in a fixed order, and nothing iterates a hash table.
//
// Cost: at most max_expansions expanded nodes, each 26 clearance lookups.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "glocal/planning/map_query.h"

namespace glocal::planning {

struct DetourGoal {
  Eigen::Vector3d p_O = Eigen::Vector3d::Zero();
  double cost_after_m = 0.0;  // >= 0: the path's length on from this goal
};

struct DetourParams {
  double radius_m = 0.6;   // least clearance of every node (> 0)
  double comfort_m = 0.8;  // clearance below which an edge costs more (>= radius_m)
  double reach_m = 1.5;    // a goal is reached this close (> 0)
  int32_t max_expansions = 20000;
};

struct Detour {
  std::vector<Eigen::Vector3d> points_O;  // from the first point after the start to the end
  size_t goal = 0;                        // index of the goal reached
  double length_m = 0.0;                  // of points_O, from the start
};

struct DetourSearch {
  std::optional<Detour> detour;  // none: no goal in reach within max_expansions
  uint64_t expansions = 0;
};

DetourSearch FindDetour(const MapQuery& map, const Eigen::Vector3d& start_O,
                        std::span<const DetourGoal> goals, const DetourParams& params);

}  // namespace glocal::planning
