#pragma once

// Which yaw lets the lidar see the way the robot flies (issue 7, the tunnels).
//
// The spinning lidar sees elevations within +-vertical_fov/2 of its own frame, and the mount's
// pitch tilts that band: with the paper's 45 degrees pitched 15 degrees down, the body sees from
// -37.5 to +7.5 degrees ahead, -22.5 to +22.5 to the sides and -7.5 to +37.5 behind. A robot
// that faces the way it climbs more steeply than 7.5 degrees therefore flies into space it has
// never seen, where the window's clearance (unknown counted as free) stops nothing: in the
// tunnels, seed 2 at moderate drift climbed a global path at 18 degrees straight into a wall
// 10 degrees above its heading. Turned so that the climb lies inside the band, the robot sees
// the space it is about to enter.

#include <Eigen/Core>

#include "glocal/sensing/lidar.h"

namespace glocal::planning {

class FlightView {
 public:
  // margin_deg: how far inside the band the direction must lie (the body's extent around the
  // line of flight; the outermost beams are 1.5 degrees apart). The lidar config must be valid.
  FlightView(const sensing::LidarConfig& lidar, double margin_deg);

  // Elevation (rad) of the direction d_O in the sensor frame with the body at yaw (zero roll and
  // pitch). d_O need not be unit; it must not be zero.
  double SensorElevation(double yaw, const Eigen::Vector3d& d_O) const;
  // The lidar sees d_O from a body at yaw, at least the margin inside its band.
  bool Sees(double yaw, const Eigen::Vector3d& d_O) const;
  // The yaw nearest the heading of d_O (its horizontal direction; fallback_yaw for a vertical
  // d_O) at which Sees(yaw, d_O): the heading itself when it sees d_O, else the first seeing yaw
  // in 5-degree steps to the left and right alternately. Where no yaw sees it (a climb or a
  // descent steeper than the band allows), the yaw that brings it closest to the band.
  double YawFor(const Eigen::Vector3d& d_O, double fallback_yaw) const;

 private:
  Eigen::Matrix3d R_S_B_;  // body to sensor rotation
  double half_band_rad_;   // half the field of view less the margin
};

}  // namespace glocal::planning
