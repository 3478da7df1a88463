#include "glocal/voxel/projective_integrator.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <numbers>
#include <thread>
#include <unordered_set>

namespace glocal::voxel {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr float kTwoPi = 2.0f * std::numbers::pi_v<float>;

// atan2 by a minimax polynomial (max error ~1e-5 rad, a thousandth of a pixel): the per-voxel
// projection is dominated by libm's atan2 otherwise. Deterministic like any pure function.
inline float FastAtan2(float y, float x) {
  const float ax = std::fabs(x);
  const float ay = std::fabs(y);
  const float mx = std::max(ax, ay);
  if (mx == 0.0f) return 0.0f;
  const float a = std::min(ax, ay) / mx;
  const float s = a * a;
  float r =
      ((((-0.0117212f * s + 0.05265332f) * s - 0.11643287f) * s + 0.19354346f) * s - 0.33262347f) *
          s * a +
      0.99997726f * a;
  if (ay > ax) r = 0.5f * std::numbers::pi_v<float> - r;
  if (x < 0.0f) r = std::numbers::pi_v<float> - r;
  return y < 0.0f ? -r : r;
}

inline int32_t RoundToInt(float x) { return static_cast<int32_t>(x + (x >= 0.0f ? 0.5f : -0.5f)); }

// Runs f(i) for i in [0, n) on `threads` threads; which thread runs which i does not matter to
// the callers (each i owns its data).
template <class F>
void ParallelFor(int threads, size_t n, F&& f) {
  const int t = static_cast<int>(std::min<size_t>(std::max(threads, 1), n));
  if (t <= 1) {
    for (size_t i = 0; i < n; ++i) f(i);
    return;
  }
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i = next.fetch_add(1); i < n; i = next.fetch_add(1)) f(i);
  };
  std::vector<std::jthread> pool;
  pool.reserve(t - 1);
  for (int k = 1; k < t; ++k) pool.emplace_back(work);
  work();
}

}  // namespace

void ProjectiveIntegratorConfig::Validate(ConfigErrors& e) const {
  e.Check(rows >= 2 && rows <= 4096, "rows", rows, "must be in [2, 4096]");
  e.Check(columns >= 3 && columns <= 65536, "columns", columns, "must be in [3, 65536]");
  e.Check(vertical_fov_deg > 0.0 && vertical_fov_deg < 180.0, "vertical_fov_deg", vertical_fov_deg,
          "must be in (0, 180)");
  e.Check(min_ray_m >= 0.0, "min_ray_m", min_ray_m, "must be >= 0");
  e.Check(max_ray_m > min_ray_m && max_ray_m <= 1000.0, "max_ray_m", max_ray_m,
          "must be > min_ray_m and <= 1000");
  e.Check(truncation_m > 0.0, "truncation_m", truncation_m, "must be > 0");
  e.Check(min_returns_fraction_for_clearing >= 0.0 && min_returns_fraction_for_clearing <= 1.0,
          "min_returns_fraction_for_clearing", min_returns_fraction_for_clearing,
          "must be in [0, 1]");
  e.Check(discontinuity_range_fraction >= 0.0 && discontinuity_range_fraction <= 1.0,
          "discontinuity_range_fraction", discontinuity_range_fraction, "must be in [0, 1]");
  e.Check(threads >= 1 && threads <= 64, "threads", threads, "must be in [1, 64]");
}

ProjectiveIntegrator::ProjectiveIntegrator(const ProjectiveIntegratorConfig& config)
    : config_(config) {
  const ConfigErrors errors = ValidateConfig(config_, "integrator");
  if (!errors.ok()) {
    std::cerr << "glocal: invalid ProjectiveIntegratorConfig:\n" << errors.ToString();
    std::abort();
  }
  const double fov = config_.vertical_fov_deg * kDegToRad;
  elevation_min_rad_ = -0.5 * fov;
  elevation_step_rad_ = fov / (config_.rows - 1);
  azimuth_step_rad_ = 2.0 * std::numbers::pi / config_.columns;
  directions_S_.reserve(static_cast<size_t>(config_.rows) * config_.columns);
  for (int32_t row = 0; row < config_.rows; ++row) {
    const double elevation = elevation_min_rad_ + row * elevation_step_rad_;
    for (int32_t column = 0; column < config_.columns; ++column) {
      const double azimuth = column * azimuth_step_rad_;
      directions_S_.emplace_back(std::cos(elevation) * std::cos(azimuth),
                                 std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
    }
  }
}

double ProjectiveIntegrator::WeightConstant(double voxel_size_m) const {
  const double fov = config_.vertical_fov_deg * kDegToRad;
  return (voxel_size_m * config_.columns / (2.0 * std::numbers::pi)) *
         (voxel_size_m * config_.rows / fov);
}

RangeImage ProjectiveIntegrator::MakeRangeImage(std::span<const Eigen::Vector3f> points_S,
                                                RangeImageStats* stats) const {
  RangeImageStats local;
  RangeImageStats& st = stats ? *stats : local;
  st = RangeImageStats{};
  st.points = static_cast<uint32_t>(points_S.size());

  RangeImage image;
  image.rows = config_.rows;
  image.columns = config_.columns;
  const size_t pixels = static_cast<size_t>(image.rows) * image.columns;
  constexpr float kUnset = -1.0f;
  image.range_m.assign(pixels, kUnset);
  std::vector<uint8_t> too_close(pixels, 0);

  const float min_ray = static_cast<float>(config_.min_ray_m);
  const float inv_e = static_cast<float>(1.0 / elevation_step_rad_);
  const float inv_a = static_cast<float>(1.0 / azimuth_step_rad_);
  const float e_min = static_cast<float>(elevation_min_rad_);
  for (const Eigen::Vector3f& p : points_S) {
    if (!p.allFinite()) {
      ++st.non_finite;
      continue;
    }
    const float range = p.norm();
    const float h = std::sqrt(p.x() * p.x() + p.y() * p.y());
    const int32_t row = RoundToInt((FastAtan2(p.z(), h) - e_min) * inv_e);
    if (row < 0 || row >= image.rows) {
      ++st.out_of_fov;
      continue;
    }
    float azimuth = FastAtan2(p.y(), p.x());
    if (azimuth < 0.0f) azimuth += kTwoPi;
    int32_t column = RoundToInt(azimuth * inv_a);
    if (column >= image.columns) column -= image.columns;
    const size_t pixel = static_cast<size_t>(row) * image.columns + column;
    if (range < min_ray) {
      ++st.too_close;
      too_close[pixel] = 1;
      continue;
    }
    float& r = image.range_m[pixel];
    r = r == kUnset ? range : std::min(r, range);
  }

  uint32_t with_return = 0;
  for (size_t i = 0; i < pixels; ++i) {
    if (image.range_m[i] != kUnset && !too_close[i]) ++with_return;
  }
  st.pixels_with_return = with_return;
  image.clears = config_.clear_missing_returns &&
                 with_return >= config_.min_returns_fraction_for_clearing * pixels;
  const float clear = static_cast<float>(config_.max_ray_m + config_.truncation_m);
  for (size_t i = 0; i < pixels; ++i) {
    float& r = image.range_m[i];
    if (too_close[i]) {
      r = RangeImage::kInvalid;
    } else if (r == kUnset) {
      r = image.clears ? clear : RangeImage::kInvalid;
    }
  }
  return image;
}

std::vector<BlockIndex> ProjectiveIntegrator::TouchedBlocks(const RangeImage& image,
                                                            const Transform& T_L_S,
                                                            const Grid& grid) const {
  std::unordered_set<BlockIndex, IndexHash> touched;
  const Eigen::Vector3d origin = T_L_S.translation();
  const Eigen::Matrix3d R = T_L_S.rotation();
  const double inv_block = 1.0 / grid.block_size();
  const Eigen::Vector3d o = origin * inv_block;  // in block units
  for (int32_t row = 0; row < image.rows; ++row) {
    for (int32_t column = 0; column < image.columns; ++column) {
      const float r = image.at(row, column);
      if (r == RangeImage::kInvalid) continue;
      const double length = std::min<double>(r + config_.truncation_m, config_.max_ray_m);
      const Eigen::Vector3d d =
          R * directions_S_[row * image.columns + column] * (length * inv_block);
      // Amanatides-Woo over blocks from o to o + d.
      Eigen::Vector3i b = o.array().floor().cast<int32_t>();
      const Eigen::Vector3i end = (o + d).array().floor().cast<int32_t>();
      Eigen::Vector3i step;
      Eigen::Vector3d t_max, t_delta;
      for (int k = 0; k < 3; ++k) {
        if (d[k] > 0) {
          step[k] = 1;
          t_delta[k] = 1.0 / d[k];
          t_max[k] = (b[k] + 1 - o[k]) / d[k];
        } else if (d[k] < 0) {
          step[k] = -1;
          t_delta[k] = -1.0 / d[k];
          t_max[k] = (b[k] - o[k]) / d[k];
        } else {
          step[k] = 0;
          t_delta[k] = t_max[k] = std::numeric_limits<double>::infinity();
        }
      }
      touched.insert(b);
      int guard = std::abs(end.x() - b.x()) + std::abs(end.y() - b.y()) + std::abs(end.z() - b.z());
      while (guard-- > 0) {
        int k = 0;
        if (t_max[1] < t_max[k]) k = 1;
        if (t_max[2] < t_max[k]) k = 2;
        if (t_max[k] > 1.0) break;
        b[k] += step[k];
        t_max[k] += t_delta[k];
        touched.insert(b);
      }
    }
  }
  std::vector<BlockIndex> out(touched.begin(), touched.end());
  std::sort(out.begin(), out.end(), IndexLess);
  return out;
}

IntegrationResult ProjectiveIntegrator::Integrate(const RangeImage& image, const Transform& T_L_S,
                                                  std::vector<BlockIndex> blocks,
                                                  TsdfLayer& layer) const {
  return Apply(image, T_L_S, std::move(blocks), layer, +1);
}

IntegrationResult ProjectiveIntegrator::Deintegrate(const RangeImage& image, const Transform& T_L_S,
                                                    std::vector<BlockIndex> blocks,
                                                    TsdfLayer& layer) const {
  return Apply(image, T_L_S, std::move(blocks), layer, -1);
}

IntegrationResult ProjectiveIntegrator::IntegrateScan(std::span<const Eigen::Vector3f> points_S,
                                                      const Transform& T_L_S,
                                                      TsdfLayer& layer) const {
  const RangeImage image = MakeRangeImage(points_S);
  return Integrate(image, T_L_S, TouchedBlocks(image, T_L_S, layer.grid()), layer);
}

IntegrationResult ProjectiveIntegrator::Apply(const RangeImage& image, const Transform& T_L_S,
                                              std::vector<BlockIndex> blocks, TsdfLayer& layer,
                                              int sign) const {
  if (image.rows != config_.rows || image.columns != config_.columns) {
    std::cerr << "glocal: range image " << image.rows << "x" << image.columns
              << " does not match the integrator's " << config_.rows << "x" << config_.columns
              << std::endl;
    std::abort();
  }
  const Grid& grid = layer.grid();
  std::vector<TsdfBlock*> targets(blocks.size(), nullptr);
  for (size_t i = 0; i < blocks.size(); ++i) {
    targets[i] = sign > 0 ? &layer.Allocate(blocks[i]) : layer.Find(blocks[i]);
  }

  // Sensor-frame geometry in float: every voxel's update is computed the same way every time.
  const Transform T_S_L = T_L_S.inverse();
  const Eigen::Matrix3f R_S_L = T_S_L.rotation().cast<float>();
  const float vs = static_cast<float>(grid.voxel_size());
  const int32_t vps = grid.voxels_per_side();
  const Eigen::Vector3f ax = R_S_L.col(0) * vs, ay = R_S_L.col(1) * vs, az = R_S_L.col(2) * vs;
  const float min2 = static_cast<float>(config_.min_ray_m * config_.min_ray_m);
  const float max2 = static_cast<float>(config_.max_ray_m * config_.max_ray_m);
  const float tau = static_cast<float>(config_.truncation_m);
  const float half_tau = 0.5f * tau;
  const float discontinuity_ratio = static_cast<float>(config_.discontinuity_range_fraction);
  const float K = static_cast<float>(WeightConstant(grid.voxel_size()));
  const float e_min = static_cast<float>(elevation_min_rad_);
  const float inv_e = static_cast<float>(1.0 / elevation_step_rad_);
  const float inv_a = static_cast<float>(1.0 / azimuth_step_rad_);
  const int32_t rows = image.rows, cols = image.columns;
  const float* px = image.range_m.data();
  const float block_radius = 0.5f * std::sqrt(3.0f) * static_cast<float>(grid.block_size());
  const float max_ray = static_cast<float>(config_.max_ray_m);

  std::vector<uint64_t> updates(blocks.size(), 0);
  ParallelFor(config_.threads, blocks.size(), [&](size_t i) {
    TsdfBlock* block = targets[i];
    if (block == nullptr) {
      std::cerr << "glocal: de-integrating a scan from block (" << blocks[i].transpose()
                << ") that does not exist: the layer was not built by Integrate" << std::endl;
      std::abort();
    }
    // Voxel (0,0,0)'s centre in S.
    const Eigen::Vector3d c0 = grid.BlockOrigin(blocks[i]) + Eigen::Vector3d::Constant(0.5 * vs);
    const Eigen::Vector3f p0 = (T_S_L * c0).cast<float>();
    const Eigen::Vector3f centre = p0 + (ax + ay + az) * (0.5f * (vps - 1));
    if (centre.norm() - block_radius > max_ray) return;
    uint64_t n = 0;
    int32_t used_delta = 0;
    int32_t linear = 0;
    for (int32_t z = 0; z < vps; ++z) {
      for (int32_t y = 0; y < vps; ++y) {
        const Eigen::Vector3f row_start =
            p0 + static_cast<float>(y) * ay + static_cast<float>(z) * az;
        for (int32_t x = 0; x < vps; ++x, ++linear) {
          const Eigen::Vector3f p = row_start + static_cast<float>(x) * ax;
          const float d2 = p.squaredNorm();
          if (d2 < min2 || d2 > max2) continue;
          const float h = std::sqrt(p.x() * p.x() + p.y() * p.y());
          const float ur = (FastAtan2(p.z(), h) - e_min) * inv_e;
          // Only between the outermost beams: beyond them nothing was measured, and the outer
          // row's range would be extrapolated (a floor seen by the top beam would then read
          // occupied above it).
          if (ur < 0.0f || ur > static_cast<float>(rows - 1)) continue;
          float azimuth = FastAtan2(p.y(), p.x());
          if (azimuth < 0.0f) azimuth += kTwoPi;
          const float uc = azimuth * inv_a;
          // Four neighbouring pixels (rows clamped, columns wrapping); ur, uc >= 0 here, so
          // truncation is floor.
          const int32_t r0 = std::min(static_cast<int32_t>(ur), rows - 2);
          const float fr = std::min(ur - static_cast<float>(r0), 1.0f);
          int32_t c0i = static_cast<int32_t>(uc);
          const float fc = uc - static_cast<float>(c0i);
          if (c0i >= cols) c0i -= cols;
          const int32_t c1i = c0i + 1 == cols ? 0 : c0i + 1;
          const float v00 = px[r0 * cols + c0i], v01 = px[r0 * cols + c1i];
          const float v10 = px[(r0 + 1) * cols + c0i], v11 = px[(r0 + 1) * cols + c1i];
          // A voxel next to a pixel that tells nothing is skipped: the nearest valid pixel's
          // range can be off by metres on a surface seen obliquely.
          if (v00 == RangeImage::kInvalid || v01 == RangeImage::kInvalid ||
              v10 == RangeImage::kInvalid || v11 == RangeImage::kInvalid) {
            continue;
          }
          const float bilinear =
              (1.0f - fr) * ((1.0f - fc) * v00 + fc * v01) + fr * ((1.0f - fc) * v10 + fc * v11);
          const float lowest = std::min(std::min(v00, v01), std::min(v10, v11));
          // A depth discontinuity (an edge in front of a farther surface) rather than a surface
          // seen obliquely, whose neighbouring rows differ by a fraction of their range.
          const float jump = std::max(half_tau, discontinuity_ratio * lowest);
          const float range = bilinear - lowest > jump ? lowest : bilinear;
          const float d = std::sqrt(d2);
          const float sdf = range - d;
          if (sdf < -tau) continue;
          const int32_t wq = RoundToInt(K / std::max(d2, 1.0f) * kWeightScale);
          if (wq <= 0) continue;
          const int32_t dq = RoundToInt(std::min(sdf, tau) * kDistanceScale);
          TsdfVoxel& v = block->at(linear);
          const bool was_observed = v.observations > 0;
          v.weighted_distance += sign * static_cast<int64_t>(wq) * dq;
          v.weight += sign * wq;
          v.observations += sign;
          const bool is_observed = v.observations > 0;
          used_delta += static_cast<int32_t>(is_observed) - static_cast<int32_t>(was_observed);
          ++n;
        }
      }
    }
    block->used += used_delta;
    updates[i] = n;
  });

  IntegrationResult result;
  for (size_t i = 0; i < blocks.size(); ++i) {
    result.voxel_updates += updates[i];
    if (updates[i] > 0) result.blocks.push_back(blocks[i]);
    if (targets[i]->used == 0) layer.Remove(blocks[i]);
  }
  return result;
}

}  // namespace glocal::voxel
