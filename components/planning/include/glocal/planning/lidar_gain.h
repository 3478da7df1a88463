#pragma once

// The local planner's viewpoint gain (paper §"Local Planning", reference §6.3): the number of
// distinct unknown voxels the lidar would see from a viewpoint, at the best of a few yaws.
//
// The rays are the simulated lidar's own beams (sensing::Lidar: every azimuth_stride-th column,
// every beam_stride-th ring) through its mount T_B_S, from a body at the viewpoint with zero roll
// and pitch. Each ray runs from the sensor origin for the range and visits every voxel it passes
// through (voxel::CastRay) until an occupied one occludes it; unknown voxels on the way count,
// each once however many rays meet it. Unlike the original, no voxel is skipped (it stepped rays
// by 0.4 m, two voxels) and no ray is borrowed from its neighbours (its multi-resolution casting
// let every 4th ray stand for the others within 2.5 m), so the count is exact for the rays cast.
//
// Cost per Evaluate: num_yaws * rays() DDA walks of up to range / voxel_size * sqrt(3) voxels,
// one MapQuery::GainState per voxel visited, and a bit per voxel of the rays' bounding box as
// scratch (~(2 range / voxel_size)^3 bits). The scratch is local to the call, so one LidarGain
// can serve several threads.

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "glocal/common/config.h"
#include "glocal/planning/gain.h"
#include "glocal/planning/map_query.h"
#include "glocal/sensing/lidar.h"

namespace glocal::planning {

struct GainConfig {
  int32_t num_yaws = 4;
  int32_t azimuth_stride = 3;
  int32_t beam_stride = 2;
  double max_range_m = 0.0;  // 0: the lidar's max_range_m

  template <class V>
  void VisitFields(V& v) {
    v("num_yaws", num_yaws, "yaws tried, evenly over 360 deg from the yaw hint; the best is kept");
    v("azimuth_stride", azimuth_stride, "cast every k-th azimuth column of the lidar");
    v("beam_stride", beam_stride, "cast every k-th beam (ring) of the lidar");
    v("max_range_m", max_range_m, "length of each ray (0: the lidar's max_range_m)");
  }
  void Validate(ConfigErrors& e) const;
};

class LidarGain {
 public:
  // Both configs must be valid; an invalid one aborts with its errors.
  LidarGain(const sensing::LidarConfig& lidar_config, const GainConfig& config);

  // The distinct unknown voxels (MapQuery::GainState) the rays see from a body at p_O, at the
  // best of the tried yaws (ties: the first tried; yaws wrapped to [-pi, pi)). p_O and yaw_hint
  // must be finite (aborts otherwise).
  ViewpointGain Evaluate(const MapQuery& map, const Eigen::Vector3d& p_O, double yaw_hint) const;

  // Evaluate over a map, as a GainFunction; it holds its own copy of the model, and the map must
  // outlive it.
  GainFunction Bind(const MapQuery& map) const;

  const GainConfig& config() const { return config_; }
  double range_m() const { return range_m_; }
  // Rays cast per yaw.
  size_t rays() const { return directions_B_.size(); }

 private:
  // Distinct unknown voxels seen with the body at (p_O, yaw); ends_O (one per ray) and seen are
  // scratch.
  size_t CountAtYaw(const MapQuery& map, const Eigen::Vector3d& p_O, double yaw,
                    std::vector<Eigen::Vector3d>& ends_O, std::vector<uint64_t>& seen) const;

  GainConfig config_;
  double range_m_;
  Eigen::Vector3d t_B_S_;                      // sensor origin in the body frame
  std::vector<Eigen::Vector3d> directions_B_;  // the cast beams, unit, in the body frame
};

}  // namespace glocal::planning
