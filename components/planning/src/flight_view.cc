#include "glocal/planning/flight_view.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Geometry>

#include "glocal/common/result.h"
#include "glocal/common/transform.h"

namespace glocal::planning {

namespace {

constexpr double kYawStepRad = 5.0 * kDegToRad;

}  // namespace

FlightView::FlightView(const sensing::LidarConfig& lidar, double margin_deg)
    : R_S_B_(sensing::Lidar(lidar).T_B_S().rotation().transpose()),
      half_band_rad_((lidar.vertical_fov_deg / 2.0 - margin_deg) * kDegToRad) {
  if (!std::isfinite(margin_deg) || margin_deg < 0.0) Die("FlightView: margin_deg must be >= 0");
}

double FlightView::SensorElevation(double yaw, const Eigen::Vector3d& d_O) const {
  const Eigen::Vector3d d_B = Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()) * d_O;
  const Eigen::Vector3d d_S = R_S_B_ * d_B.normalized();
  return std::asin(std::clamp(d_S.z(), -1.0, 1.0));
}

bool FlightView::Sees(double yaw, const Eigen::Vector3d& d_O) const {
  return std::abs(SensorElevation(yaw, d_O)) <= half_band_rad_;
}

double FlightView::YawFor(const Eigen::Vector3d& d_O, double fallback_yaw) const {
  const double heading = d_O.head<2>().norm() > 1e-9 ? std::atan2(d_O.y(), d_O.x()) : fallback_yaw;
  double best_yaw = heading;
  double best_excess = std::numeric_limits<double>::infinity();
  const int steps = static_cast<int>(std::lround(std::numbers::pi / kYawStepRad));
  for (int i = 0; i <= steps; ++i) {
    for (const int sign : {1, -1}) {
      if (sign < 0 && (i == 0 || i == steps)) continue;
      const double yaw = WrapAngle(heading + sign * i * kYawStepRad);
      const double excess = std::abs(SensorElevation(yaw, d_O)) - half_band_rad_;
      if (excess <= 0.0) return yaw;
      if (excess < best_excess) {
        best_excess = excess;
        best_yaw = yaw;
      }
    }
  }
  return best_yaw;
}

}  // namespace glocal::planning
