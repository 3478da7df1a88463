#pragma once

// A spinning multi-beam lidar simulated by ray casting (paper: 32 beams over 45 degrees, 200
// points per ring, 10 Hz, 10.5 m, mounted 15 degrees pitched down).
//
// Frames: sensor S has x forward, y left, z up; a beam's elevation is positive upwards and its
// azimuth counter-clockwise about +z from +x. Body B likewise; T_B_S is the rotation about +y by
// +mount_pitch_down_deg (which tilts the sensor's x axis downwards) plus mount_translation_m.
//
// A scan is a snapshot: the whole revolution is cast from the one pose at the capture time, so
// there is no motion distortion.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "glocal/common/config.h"
#include "glocal/common/random.h"
#include "glocal/common/transform.h"
#include "glocal/world/mesh_index.h"

namespace glocal::sensing {

struct LidarConfig {
  int32_t num_beams = 32;
  double vertical_fov_deg = 45.0;
  int32_t points_per_revolution = 200;
  double rate_hz = 10.0;
  double max_range_m = 10.5;
  double min_range_m = 0.0;
  double mount_pitch_down_deg = 15.0;
  std::vector<double> mount_translation_m = {0.0, 0.0, 0.0};
  double range_noise_sigma_m = 0.0;

  template <class V>
  void VisitFields(V& v) {
    v("num_beams", num_beams, "beams (rings), evenly from -fov/2 to +fov/2 inclusive");
    v("vertical_fov_deg", vertical_fov_deg, "vertical field of view, centred on the horizon");
    v("points_per_revolution", points_per_revolution, "azimuths per ring, evenly over 360 deg");
    v("rate_hz", rate_hz, "revolutions (scans) per second");
    v("max_range_m", max_range_m, "surfaces farther than this give no return");
    v("min_range_m", min_range_m, "surfaces closer than this give no return");
    v("mount_pitch_down_deg", mount_pitch_down_deg, "rotation of the sensor about body +y");
    v("mount_translation_m", mount_translation_m, "[x, y, z] of the sensor in the body frame");
    v("range_noise_sigma_m", range_noise_sigma_m,
      "std of Gaussian noise along each ray (0: exact)");
  }
  void Validate(ConfigErrors& e) const;
};

class Lidar {
 public:
  // The config must be valid (ValidateConfig); an invalid one aborts with its errors.
  explicit Lidar(const LidarConfig& config);

  const LidarConfig& config() const { return config_; }
  const Transform& T_B_S() const { return T_B_S_; }
  // Unit beam directions in S, ordered by (azimuth column, beam): index = column * num_beams +
  // beam, beams from the lowest elevation up.
  std::span<const Eigen::Vector3f> directions_S() const { return directions_S_; }
  size_t rays() const { return directions_S_.size(); }
  double period_s() const { return 1.0 / config_.rate_hz; }

  // Casts every beam from T_W_S and writes the returns, in the sensor frame and in the order of
  // directions_S(), to points_S (cleared first). A beam returns a point when its surface's true
  // distance lies in [min_range_m, max_range_m]; with range_noise_sigma_m > 0 the range is then
  // perturbed by N(0, sigma) drawn from rng (one draw per returned point, in order) and clamped
  // to >= 0, so a noisy point may lie up to a few sigma outside the range limits.
  void Capture(const world::MeshIndex& world, const Transform& T_W_S, Rng& rng,
               std::vector<Eigen::Vector3f>& points_S) const;

 private:
  LidarConfig config_;
  Transform T_B_S_;
  std::vector<Eigen::Vector3f> directions_S_;
  // Scratch of Capture, per instance: a Lidar is used by one thread at a time.
  mutable std::vector<Eigen::Vector3f> directions_W_;
  mutable std::vector<float> ranges_;
};

}  // namespace glocal::sensing
