#include "glocal/planning/lidar_gain.h"

#include <cmath>
#include <memory>
#include <numbers>
#include <string_view>

#include <Eigen/Geometry>

#include "glocal/common/result.h"
#include "glocal/common/transform.h"
#include "glocal/voxel/queries.h"

namespace glocal::planning {

void GainConfig::Validate(ConfigErrors& e) const {
  const auto at_least_one = [&e](std::string_view field, int32_t value) {
    e.Check(value >= 1, field, value, "must be >= 1");
  };
  at_least_one("num_yaws", num_yaws);
  at_least_one("azimuth_stride", azimuth_stride);
  at_least_one("beam_stride", beam_stride);
  e.Check(std::isfinite(max_range_m) && max_range_m >= 0.0, "max_range_m", max_range_m,
          "must be finite and >= 0 (0: the lidar's max_range_m)");
}

LidarGain::LidarGain(const sensing::LidarConfig& lidar_config, const GainConfig& config)
    : config_(config) {
  const ConfigErrors errors = ValidateConfig(config_, "gain");
  if (!errors.ok()) Die("invalid GainConfig:\n" + errors.ToString());
  const sensing::Lidar lidar(lidar_config);
  range_m_ = config_.max_range_m > 0.0 ? config_.max_range_m : lidar_config.max_range_m;
  t_B_S_ = lidar.T_B_S().translation();
  const Eigen::Matrix3d R_B_S = lidar.T_B_S().linear();
  const int32_t beams = lidar_config.num_beams;
  for (int32_t column = 0; column < lidar_config.points_per_revolution;
       column += config_.azimuth_stride) {
    for (int32_t beam = 0; beam < beams; beam += config_.beam_stride) {
      const Eigen::Vector3f& d_S = lidar.directions_S()[static_cast<size_t>(column) * beams + beam];
      // Normalized in double so that every ray is range_m_ long to rounding, not to float eps.
      directions_B_.push_back((R_B_S * d_S.cast<double>()).normalized());
    }
  }
}

ViewpointGain LidarGain::Evaluate(const MapQuery& map, const Eigen::Vector3d& p_O,
                                  double yaw_hint) const {
  if (!p_O.allFinite() || !std::isfinite(yaw_hint)) Die("LidarGain: the viewpoint is not finite");
  std::vector<Eigen::Vector3d> ends_O(directions_B_.size());
  std::vector<uint64_t> seen;
  ViewpointGain best;
  for (int32_t k = 0; k < config_.num_yaws; ++k) {
    const double yaw = WrapAngle(yaw_hint + 2.0 * std::numbers::pi * k / config_.num_yaws);
    const double voxels = static_cast<double>(CountAtYaw(map, p_O, yaw, ends_O, seen));
    if (k == 0 || voxels > best.voxels) best = {voxels, yaw};
  }
  return best;
}

GainFunction LidarGain::Bind(const MapQuery& map) const {
  // Shared, not captured by value: std::function copies its target whenever it is copied.
  auto model = std::make_shared<const LidarGain>(*this);
  return [model, &map](const Eigen::Vector3d& p_O, double yaw_hint) {
    return model->Evaluate(map, p_O, yaw_hint);
  };
}

size_t LidarGain::CountAtYaw(const MapQuery& map, const Eigen::Vector3d& p_O, double yaw,
                             std::vector<Eigen::Vector3d>& ends_O,
                             std::vector<uint64_t>& seen) const {
  const voxel::Grid& grid = map.grid();
  const Eigen::Matrix3d R_O_B = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d s_O = p_O + R_O_B * t_B_S_;

  // A DDA walk moves monotonically along each axis from its start voxel to its end voxel, so
  // every voxel of every ray lies in the box of the rays' end voxels: one bit per voxel of that
  // box marks the unknown voxels counted so far (deterministic, and ~160 KB at 10.5 m, 0.2 m).
  // The ends are kept so that the walks end exactly where the box was computed.
  voxel::VoxelIndex lo = grid.VoxelOf(s_O);
  voxel::VoxelIndex hi = lo;
  for (size_t i = 0; i < directions_B_.size(); ++i) {
    ends_O[i] = s_O + range_m_ * (R_O_B * directions_B_[i]);
    const voxel::VoxelIndex end = grid.VoxelOf(ends_O[i]);
    lo = lo.cwiseMin(end);
    hi = hi.cwiseMax(end);
  }
  const Eigen::Vector3i size = hi - lo + Eigen::Vector3i::Ones();
  const size_t bits = static_cast<size_t>(size.x()) * size.y() * size.z();
  seen.assign((bits + 63) / 64, 0);

  size_t count = 0;
  const auto visit = [&](const voxel::VoxelIndex& v) {
    const voxel::VoxelState state = map.GainState(v);
    if (state == voxel::VoxelState::kOccupied) return false;
    if (state == voxel::VoxelState::kUnknown) {
      const Eigen::Vector3i local = v - lo;
      if ((local.array() < 0).any() || (local.array() >= size.array()).any()) {
        Die("LidarGain: a ray left the box of its end voxels");
      }
      const size_t bit =
          (static_cast<size_t>(local.z()) * size.y() + local.y()) * size.x() + local.x();
      uint64_t& word = seen[bit >> 6];
      const uint64_t mask = uint64_t{1} << (bit & 63);
      count += (word & mask) == 0 ? 1 : 0;
      word |= mask;
    }
    return true;
  };
  for (const Eigen::Vector3d& end_O : ends_O) voxel::CastRay(grid, s_O, end_O, visit);
  return count;
}

}  // namespace glocal::planning
