#pragma once

// The map as the exploration planner needs it (issue 7, reference §5), in core types. The node
// implements it over its mirrors of the sliding window (TSDF + ESDF) and of the local area
// (LayerMapQuery); unit tests use fakes.
//
// Collision checks trust the sliding window only: it is drift-free around the robot, while the
// submaps and the local area may be misaligned by drift. A ball is traversable when the window
// observed the voxel containing its centre and that voxel's ESDF distance (unknown space counted
// as free) is at least the radius plus half the voxel diagonal, as voxel::IsSphereTraversable
// judges it; where the window has not observed the centre, only inside the clearing sphere
// around the robot (the lidar's blind zone: reference §5, clearing radius 1.1 m). Segments are
// sampled as voxel::IsSegmentTraversable samples them.
//
// Unknown space inside a ball whose centre is observed does not count. Counting it (the
// conservative ESDF) was tried and stalls the robot: the lidar, pitched 15 degrees down, sees
// only 7.5 degrees above the horizon ahead, so the space above the flight level ahead is unknown
// until the robot has passed it. The price is that an unseen ceiling does not stop a viewpoint;
// the local planner therefore limits how steeply its edges climb
// (LocalPlannerConfig::max_edge_elevation_deg).
//
// Gains look at the window first and the local area where the window has not observed a voxel.

#include <optional>

#include <Eigen/Core>

#include "glocal/voxel/grid.h"
#include "glocal/voxel/voxels.h"

namespace glocal::planning {

// How the collision checks take a ball whose centre's voxel the window has not observed.
enum class Unobserved {
  kBlocked,   // SegmentObservedFree
  kClearing,  // SphereTraversable, SegmentTraversable: free inside the clearing sphere only
  kFree,      // SegmentTraversableOptimistic
};

// Whether a ball at p_O whose centre's voxel the window has not observed counts as free, as
// `unobserved` says; the clearing sphere, if set, is centred at clearing_centre_O.
bool UnobservedCountsAsFree(Unobserved unobserved, const Eigen::Vector3d& p_O,
                            const std::optional<Eigen::Vector3d>& clearing_centre_O,
                            double clearing_radius_m);

class MapQuery {
 public:
  virtual ~MapQuery() = default;

  // The voxel grid of the window (gains count voxels of this grid).
  virtual const voxel::Grid& grid() const = 0;

  // A ball of radius_m at p_O is free of every obstacle the window knows (see above).
  virtual bool SphereTraversable(const Eigen::Vector3d& p_O, double radius_m) const = 0;
  // A ball of radius_m can move along the segment from a_O to b_O.
  virtual bool SegmentTraversable(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O,
                                  double radius_m) const = 0;
  // The same with every sample whose voxel the window has not observed accepted: nothing the
  // window knows is in the way. For flying back into space the window no longer holds (global
  // paths); the window fills in ahead of the robot and the collision guard re-checks.
  virtual bool SegmentTraversableOptimistic(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O,
                                            double radius_m) const = 0;
  // The same with no clearing sphere either: the window observed the voxel of every sample and
  // sees its ball free. For what the robot is about to fly into: the clearing sphere lets it
  // start, it must not stand in for having seen the way ahead (tunnels, seed 4, moderate drift:
  // a 0.57 m segment up a 36.5 degree climb, all inside the sphere, passed the view check, and
  // the robot flew a line no yaw lets the lidar see until it touched the wall).
  virtual bool SegmentObservedFree(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O,
                                   double radius_m) const = 0;
  // The window's ESDF distance at p_O (unknown space counted as free), or nullopt where the
  // window has not observed the voxel of p_O.
  virtual std::optional<double> WindowDistance(const Eigen::Vector3d& p_O) const = 0;

  // What a sensor would find at the voxel (in the window's grid, odometry frame): the window's
  // state where it observed it, else the local area's (kUnknown where neither did).
  virtual voxel::VoxelState GainState(const voxel::VoxelIndex& v_O) const = 0;
};

// The point within reach_m of p whose window distance is largest: p itself or a point along one
// of the 26 neighbour directions, in voxel steps, that a straight line from p reaches through
// nothing the window knows to be an obstacle (reference §5's fallback). Ties keep the first in a
// fixed order, so the answer is deterministic.
Eigen::Vector3d SafestNearby(const MapQuery& map, const Eigen::Vector3d& p, double reach_m);

}  // namespace glocal::planning
