#pragma once

// What the local planner asks about the global map near the robot, and the paper's "No Local
// Area" ablation that answers it without a merged map: ask the spatial index which submaps are
// at the point and look the point up in each of them.
//
// Both implementations answer at the centre c_O of the O-frame voxel (of the submaps' grid)
// containing the point, mapped into each submap's frame with the same arithmetic
// (OdomToSubmap), and combine the integer sums of every submap whose voxel there is observed.
// So for the same poses SubmapQuery and LocalArea give the same answer, bit for bit, wherever
// the local area holds every submap the index lists at the point.

#include <cmath>
#include <cstdint>
#include <functional>
#include <map>

#include <Eigen/Core>

#include "glocal/common/config.h"
#include "glocal/common/transform.h"
#include "glocal/submaps/submap_data.h"
#include "glocal/voxel/grid.h"
#include "glocal/voxel/spatial_index.h"
#include "glocal/voxel/voxels.h"

namespace glocal::submaps {

// The interface the planner needs from the global map around the robot.
class LocalMapView {
 public:
  virtual ~LocalMapView() = default;
  // Unknown where no submap observed the voxel containing p_O; otherwise occupied at or below
  // the occupied distance of the combined TSDF, free above.
  virtual voxel::VoxelState StateAt(const Eigen::Vector3d& p_O) const = 0;
  // Some submap observed the voxel containing p_O.
  virtual bool Observed(const Eigen::Vector3d& p_O) const = 0;
};

// The submap stored under an id, or nullptr if there is none. The id is the caller's key, so
// one ProcessedSubmap may stand for several ids (its own id() is not read).
using SubmapLookup = std::function<const ProcessedSubmap*(uint32_t id)>;
// A lookup into a map; the map must outlive the lookup.
SubmapLookup LookupIn(const std::map<uint32_t, ProcessedSubmap>& submaps);

// p_M = T_O_M^-1 * p_O for a 4-DoF pose, with cos/sin computed once. Inline and branch-free so
// that every caller gets the same bits for the same point and pose.
class OdomToSubmap {
 public:
  explicit OdomToSubmap(const Pose4Dof& T_O_M)
      : cos_(std::cos(T_O_M.yaw())), sin_(std::sin(T_O_M.yaw())), t_(T_O_M.position()) {}
  Eigen::Vector3d operator()(const Eigen::Vector3d& p_O) const {
    const double dx = p_O.x() - t_.x();
    const double dy = p_O.y() - t_.y();
    return {cos_ * dx + sin_ * dy, cos_ * dy - sin_ * dx, p_O.z() - t_.z()};
  }

 private:
  double cos_;
  double sin_;
  Eigen::Vector3d t_;
};

namespace local_map_detail {
// sum += sign * v (sign +1 or -1) on the integer sums; aborts on int overflow rather than wrap.
void Accumulate(voxel::TsdfVoxel& sum, const voxel::TsdfVoxel& v, int sign);
}  // namespace local_map_detail

struct SubmapQueryConfig {
  // Occupied at or below this combined TSDF distance (one voxel in the original).
  double occupied_distance_m = 0.2;

  template <class V>
  void VisitFields(V& v) {
    v("occupied_distance_m", occupied_distance_m,
      "a voxel is occupied at or below this TSDF distance, free above");
  }
  void Validate(ConfigErrors& e) const;
};

class SubmapQuery : public LocalMapView {
 public:
  // layer: the submaps' LayerConfig (the grid points are snapped to). The index, the pose table
  // and whatever the lookup reads are referenced, not copied, and must outlive the query; every
  // id the index returns must have a pose and a submap (aborts otherwise). The config must be
  // valid (aborts otherwise).
  SubmapQuery(const voxel::LayerConfig& layer, const SubmapQueryConfig& config,
              const voxel::SpatialIndex& index, const std::map<uint32_t, Pose4Dof>& poses,
              SubmapLookup submaps);

  voxel::VoxelState StateAt(const Eigen::Vector3d& p_O) const override;
  bool Observed(const Eigen::Vector3d& p_O) const override;
  // The sums of all submaps observing the voxel containing p_O (all zero if none does).
  voxel::TsdfVoxel CombinedVoxelAt(const Eigen::Vector3d& p_O) const;

 private:
  // The submap's observed voxel whose cell contains c_O (mapped into M), or nullptr.
  const voxel::TsdfVoxel* ObservedVoxelIn(uint32_t id, const Eigen::Vector3d& c_O) const;

  voxel::Grid grid_;
  float occupied_distance_m_;
  const voxel::SpatialIndex& index_;
  const std::map<uint32_t, Pose4Dof>& poses_;
  SubmapLookup submaps_;
};

}  // namespace glocal::submaps
