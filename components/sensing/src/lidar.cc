#include "glocal/sensing/lidar.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <numbers>

#include "glocal/common/transform.h"

namespace glocal::sensing {

void LidarConfig::Validate(ConfigErrors& e) const {
  e.Check(num_beams >= 1 && num_beams <= 4096, "num_beams", num_beams, "must be in [1, 4096]");
  e.Check(vertical_fov_deg >= 0.0 && vertical_fov_deg <= 180.0, "vertical_fov_deg",
          vertical_fov_deg, "must be in [0, 180]");
  e.Check(points_per_revolution >= 1 && points_per_revolution <= 100000, "points_per_revolution",
          points_per_revolution, "must be in [1, 100000]");
  e.Check(rate_hz > 0.0 && rate_hz <= 1000.0, "rate_hz", rate_hz, "must be in (0, 1000]");
  e.Check(max_range_m > 0.0 && std::isfinite(max_range_m), "max_range_m", max_range_m,
          "must be > 0 and finite");
  e.Check(min_range_m >= 0.0 && min_range_m < max_range_m, "min_range_m", min_range_m,
          "must be >= 0 and < max_range_m");
  e.Check(mount_pitch_down_deg >= -90.0 && mount_pitch_down_deg <= 90.0, "mount_pitch_down_deg",
          mount_pitch_down_deg, "must be in [-90, 90]");
  e.Check(mount_translation_m.size() == 3, "mount_translation_m", mount_translation_m,
          "must have 3 elements [x, y, z]");
  e.Check(range_noise_sigma_m >= 0.0, "range_noise_sigma_m", range_noise_sigma_m, "must be >= 0");
}

Lidar::Lidar(const LidarConfig& config) : config_(config) {
  const ConfigErrors errors = ValidateConfig(config_, "lidar");
  if (!errors.ok()) {
    std::cerr << "glocal: invalid LidarConfig:\n" << errors.ToString();
    std::abort();
  }
  T_B_S_ = MakeTransform(
      Vector3(config_.mount_translation_m[0], config_.mount_translation_m[1],
              config_.mount_translation_m[2]),
      Quaternion(Eigen::AngleAxisd(config_.mount_pitch_down_deg * kDegToRad, Vector3::UnitY())));

  const int beams = config_.num_beams;
  const int columns = config_.points_per_revolution;
  const double fov = config_.vertical_fov_deg * kDegToRad;
  directions_S_.reserve(static_cast<size_t>(beams) * columns);
  for (int column = 0; column < columns; ++column) {
    const double azimuth = 2.0 * std::numbers::pi * column / columns;
    for (int beam = 0; beam < beams; ++beam) {
      const double elevation = beams == 1 ? 0.0 : -0.5 * fov + fov * beam / (beams - 1);
      directions_S_.emplace_back(Vector3(std::cos(elevation) * std::cos(azimuth),
                                         std::cos(elevation) * std::sin(azimuth),
                                         std::sin(elevation))
                                     .cast<float>());
    }
  }
  directions_W_.resize(directions_S_.size());
  ranges_.resize(directions_S_.size());
}

void Lidar::Capture(const world::MeshIndex& world, const Transform& T_W_S, Rng& rng,
                    std::vector<Eigen::Vector3f>& points_S) const {
  points_S.clear();
  const Eigen::Matrix3f R_W_S = T_W_S.linear().cast<float>();
  for (size_t i = 0; i < directions_S_.size(); ++i) directions_W_[i] = R_W_S * directions_S_[i];
  world.CastMany(T_W_S.translation(), directions_W_, config_.max_range_m, ranges_);
  const double sigma = config_.range_noise_sigma_m;
  for (size_t i = 0; i < directions_S_.size(); ++i) {
    const float range = ranges_[i];
    if (!(range <= config_.max_range_m) || range < config_.min_range_m) continue;
    double measured = range;
    if (sigma > 0.0) measured = std::max(0.0, rng.Normal(measured, sigma));
    points_S.push_back(directions_S_[i] * static_cast<float>(measured));
  }
}

}  // namespace glocal::sensing
