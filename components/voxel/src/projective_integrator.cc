#include "glocal/voxel/projective_integrator.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <experimental/simd>
#include <iostream>
#include <limits>
#include <numbers>
#include <unordered_set>

#include "glocal/common/parallel.h"
#include "glocal/common/transform.h"

namespace glocal::voxel {

namespace {

constexpr float kTwoPi = 2.0f * std::numbers::pi_v<float>;

namespace stdx = std::experimental;
// SIMD lanes of floats (SSE2's 4 on plain x86-64): the voxel projection runs over them.
using FloatLanes = stdx::native_simd<float>;
constexpr int32_t kLanes = static_cast<int32_t>(FloatLanes::size());

// atan2 by a minimax polynomial (max error ~2e-6 rad, a ten-thousandth of a pixel): the per-voxel
// projection is dominated by libm's atan2 otherwise. For float and FloatLanes alike, with the same
// operations, so both give the same result bit for bit (selects, no branches: atan2(0, 0) = 0).
template <class T>
inline T FastAtan2(T y, T x) {
  using std::abs, std::max, std::min;
  const T ax = abs(x);
  const T ay = abs(y);
  const T mx = max(ax, ay);
  T denominator = mx;
  stdx::where(mx == 0.0f, denominator) = 1.0f;
  const T a = min(ax, ay) / denominator;
  const T s = a * a;
  T r =
      ((((-0.0117212f * s + 0.05265332f) * s - 0.11643287f) * s + 0.19354346f) * s - 0.33262347f) *
          s * a +
      0.99997726f * a;
  stdx::where(ay > ax, r) = 0.5f * std::numbers::pi_v<float> - r;
  stdx::where(x < 0.0f, r) = std::numbers::pi_v<float> - r;
  stdx::where(y < 0.0f, r) = -r;
  return r;
}

inline int32_t RoundToInt(float x) { return static_cast<int32_t>(x + (x >= 0.0f ? 0.5f : -0.5f)); }

// Minimum and maximum range over rectangles of the image, by one sparse table per row (any column
// interval is the union of two power-of-two intervals). They bound the range any voxel projecting
// into the rectangle can interpolate, which lets Apply decide whole cubes of voxels at once.
class RangeBounds {
 public:
  // `storage` holds the tables (resized as needed; reusing it across scans saves page faults).
  RangeBounds(const RangeImage& image, std::vector<float>& storage)
      : rows_(image.rows),
        columns_(image.columns),
        levels_(std::bit_width(static_cast<uint32_t>(image.columns))) {
    const size_t pixels = static_cast<size_t>(rows_) * columns_;
    storage.resize(2 * levels_ * pixels);
    min_ = storage.data();
    max_ = min_ + levels_ * pixels;
    std::copy(image.range_m.begin(), image.range_m.end(), min_);
    std::copy(image.range_m.begin(), image.range_m.end(), max_);
    for (int32_t k = 1; k < levels_; ++k) {
      const int32_t half = 1 << (k - 1);
      for (int32_t row = 0; row < rows_; ++row) {
        const size_t from = Offset(k - 1, row), to = Offset(k, row);
        for (int32_t c = 0; c + 2 * half <= columns_; ++c) {
          min_[to + c] = std::min(min_[from + c], min_[from + c + half]);
          max_[to + c] = std::max(max_[from + c], max_[from + c + half]);
        }
      }
    }
  }

  // Over rows [row_lo, row_hi] and columns [column_lo, column_hi], the columns taken modulo the
  // image width (an interval may wrap around azimuth 0 or cover all of it).
  void Query(int32_t row_lo, int32_t row_hi, int32_t column_lo, int32_t column_hi, float& lo,
             float& hi) const {
    lo = std::numeric_limits<float>::infinity();
    hi = -lo;
    const int32_t span = column_hi - column_lo + 1;
    int32_t a = 0, b = columns_ - 1, wrapped = -1;  // [a, b], then [0, wrapped] if any
    if (span < columns_) {
      a = column_lo % columns_;
      if (a < 0) a += columns_;
      b = a + span - 1;
      if (b >= columns_) {
        wrapped = b - columns_;
        b = columns_ - 1;
      }
    }
    for (int32_t row = row_lo; row <= row_hi; ++row) {
      QueryRow(row, a, b, lo, hi);
      if (wrapped >= 0) QueryRow(row, 0, wrapped, lo, hi);
    }
  }

 private:
  size_t Offset(int32_t level, int32_t row) const {
    return (static_cast<size_t>(level) * rows_ + row) * columns_;
  }
  void QueryRow(int32_t row, int32_t a, int32_t b, float& lo, float& hi) const {
    const int32_t k = std::bit_width(static_cast<uint32_t>(b - a + 1)) - 1;
    const size_t o = Offset(k, row);
    const int32_t b2 = b - (1 << k) + 1;
    lo = std::min(lo, std::min(min_[o + a], min_[o + b2]));
    hi = std::max(hi, std::max(max_[o + a], max_[o + b2]));
  }

  int32_t rows_;
  int32_t columns_;
  int32_t levels_;  // table k holds intervals of 2^k columns
  float* min_;      // [level][row][first column]
  float* max_;
};

// What a cube of voxels gets from a scan, decided conservatively from its bounding sphere.
enum class CubeFate {
  kSkipped,  // no voxel gets an observation
  kFree,     // every voxel in range sees valid pixels and lies a truncation in front of them
  kMixed,    // decide voxel by voxel
};

// Slack on the bounds of cube tests, far above the float and FastAtan2 errors (~2e-6 rad,
// ~1e-5 m here), so a cube is only decided when every one of its voxels agrees.
constexpr float kAngleSlackRad = 1e-3f;
constexpr float kDistanceSlackM = 1e-3f;

// The per-scan constants of the voxel update (float, the same for Integrate and Deintegrate).
struct ScanProjection {
  float min2, max2, min_ray, max_ray, tau, half_tau, discontinuity_ratio, K, e_min, inv_e, inv_a;
  int32_t rows, cols;
  const float* px;
  const RangeBounds* bounds;

  // One lane group of voxels centred at (x, y, z) in S: squared and plain distance, image
  // coordinates and unquantized weight, with the operations of the scalar formulas.
  void Project(const float* x, const float* y, const float* z, float* d2, float* d, float* ur,
               float* uc, float* weight) const {
    const FloatLanes px_S(x, stdx::element_aligned), py_S(y, stdx::element_aligned),
        pz_S(z, stdx::element_aligned);
    // The order of Eigen's squaredNorm(), as for voxels of free cubes.
    const FloatLanes squared = px_S * px_S + (py_S * py_S + pz_S * pz_S);
    const FloatLanes h = sqrt(px_S * px_S + py_S * py_S);
    ((FastAtan2(pz_S, h) - e_min) * inv_e).copy_to(ur, stdx::element_aligned);
    FloatLanes azimuth = FastAtan2(py_S, px_S);
    stdx::where(azimuth < 0.0f, azimuth) += kTwoPi;
    (azimuth * inv_a).copy_to(uc, stdx::element_aligned);
    squared.copy_to(d2, stdx::element_aligned);
    sqrt(squared).copy_to(d, stdx::element_aligned);
    (K / max(squared, FloatLanes(1.0f)) * static_cast<float>(kWeightScale))
        .copy_to(weight, stdx::element_aligned);
  }

  // The observation (quantized weight, distance) of a projected voxel, if any.
  bool Observe(float d2, float d, float ur, float uc, float weight, int32_t& wq,
               int32_t& dq) const {
    if (d2 < min2 || d2 > max2) return false;
    // Only between the outermost beams: beyond them nothing was measured, and the outer
    // row's range would be extrapolated (a floor seen by the top beam would then read
    // occupied above it).
    if (ur < 0.0f || ur > static_cast<float>(rows - 1)) return false;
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
    if (v00 == RangeImage::kInvalid || v01 == RangeImage::kInvalid || v10 == RangeImage::kInvalid ||
        v11 == RangeImage::kInvalid) {
      return false;
    }
    const float bilinear =
        (1.0f - fr) * ((1.0f - fc) * v00 + fc * v01) + fr * ((1.0f - fc) * v10 + fc * v11);
    const float lowest = std::min(std::min(v00, v01), std::min(v10, v11));
    // A depth discontinuity (an edge in front of a farther surface) rather than a surface
    // seen obliquely, whose neighbouring rows differ by a fraction of their range.
    const float jump = std::max(half_tau, discontinuity_ratio * lowest);
    const float range = bilinear - lowest > jump ? lowest : bilinear;
    const float sdf = range - d;
    if (sdf < -tau) return false;
    wq = RoundToInt(weight);
    dq = RoundToInt(std::min(sdf, tau) * kDistanceScale);
    return wq > 0;
  }

  // Observe() for a voxel of a kFree cube: its pixels are valid and its sdf is at least the
  // truncation, so only the range gate and the weight remain (the result is identical).
  bool ObserveFree(float d2, int32_t& wq, int32_t& dq) const {
    if (d2 < min2 || d2 > max2) return false;
    wq = RoundToInt(K / std::max(d2, 1.0f) * kWeightScale);
    dq = RoundToInt(tau * kDistanceScale);
    return wq > 0;
  }

  // The fate of the voxels whose centres lie within radius of centre (both in S). Every voxel
  // within angle alpha of the centre's direction, with sin(alpha) = radius / |centre|, so
  // tan(alpha) bounds alpha; elevation and (in the xy-plane) azimuth move by at most that.
  CubeFate Classify(const Eigen::Vector3f& centre, float radius) const {
    const float r = radius + kDistanceSlackM;
    const float d = centre.norm();
    if (d - r > max_ray || d + r < min_ray) return CubeFate::kSkipped;
    if (d <= 2.0f * r) return CubeFate::kMixed;  // near the sensor: angles span too much
    const float h2 = centre.x() * centre.x() + centre.y() * centre.y();
    const float elevation = FastAtan2(centre.z(), std::sqrt(h2));
    const float alpha = r / std::sqrt(d * d - r * r) + kAngleSlackRad;
    const float ur_lo = (elevation - alpha - e_min) * inv_e;
    const float ur_hi = (elevation + alpha - e_min) * inv_e;
    const float last_row = static_cast<float>(rows - 1);
    if (ur_hi < 0.0f || ur_lo > last_row) return CubeFate::kSkipped;
    // The pixels interpolated by voxels between the beams (Observe's r0 and r0 + 1).
    const int32_t row_lo = std::min(static_cast<int32_t>(std::max(ur_lo, 0.0f)), rows - 2);
    const int32_t row_hi = std::min(static_cast<int32_t>(std::min(ur_hi, last_row)), rows - 2) + 1;
    int32_t column_lo = 0, column_hi = cols;  // all of them (a cube around the z-axis)
    if (h2 > 4.0f * r * r) {
      float azimuth = FastAtan2(centre.y(), centre.x());
      if (azimuth < 0.0f) azimuth += kTwoPi;
      const float beta = r / std::sqrt(h2 - r * r) + kAngleSlackRad;
      column_lo = static_cast<int32_t>(std::floor((azimuth - beta) * inv_a));
      column_hi = static_cast<int32_t>(std::floor((azimuth + beta) * inv_a)) + 1;
    }
    float lowest, highest;
    bounds->Query(row_lo, row_hi, column_lo, column_hi, lowest, highest);
    // Every voxel behind its surface by more than a truncation (or next to an invalid pixel).
    if (highest + tau + kDistanceSlackM < d - r) return CubeFate::kSkipped;
    if (ur_lo >= 0.0f && ur_hi <= last_row && lowest != RangeImage::kInvalid &&
        lowest - (d + r) >= tau + kDistanceSlackM) {
      return CubeFate::kFree;
    }
    return CubeFate::kMixed;
  }
};

// Applies a scan to one block, cube by cube: a cube is split into octants until its fate is
// decided or it is small enough that deciding costs more than computing its voxels in lanes.
struct BlockUpdate {
  static constexpr int32_t kLeafSide = 4;

  const ScanProjection& projection;
  Eigen::Vector3f p0;          // voxel (0, 0, 0)'s centre in S
  Eigen::Vector3f ax, ay, az;  // one voxel along the block's axes, in S
  float voxel_size;
  int32_t vps;
  int sign;
  TsdfBlock& block;
  uint64_t updates = 0;
  int32_t used_delta = 0;

  // The cube of side voxels from local index (x0, y0, z0).
  void Cube(int32_t x0, int32_t y0, int32_t z0, int32_t side) {
    const float half = 0.5f * static_cast<float>(side - 1);
    const Eigen::Vector3f centre = p0 + (static_cast<float>(x0) + half) * ax +
                                   (static_cast<float>(y0) + half) * ay +
                                   (static_cast<float>(z0) + half) * az;
    const CubeFate fate = projection.Classify(centre, std::sqrt(3.0f) * half * voxel_size);
    if (fate == CubeFate::kSkipped) return;
    if (fate == CubeFate::kFree) {
      FreeVoxels(x0, y0, z0, side);
    } else if (side <= kLeafSide) {
      MixedVoxels(x0, y0, z0, side);
    } else {
      const int32_t s = side / 2;
      for (int32_t k = 0; k < 8; ++k)
        Cube(x0 + (k & 1) * s, y0 + (k >> 1 & 1) * s, z0 + (k >> 2) * s, s);
    }
  }

  // A kFree cube: only the distances matter.
  void FreeVoxels(int32_t x0, int32_t y0, int32_t z0, int32_t side) {
    for (int32_t z = z0; z < z0 + side; ++z) {
      for (int32_t y = y0; y < y0 + side; ++y) {
        const Eigen::Vector3f row_start =
            p0 + static_cast<float>(y) * ay + static_cast<float>(z) * az;
        for (int32_t x = x0; x < x0 + side; ++x) {
          const Eigen::Vector3f p = row_start + static_cast<float>(x) * ax;
          int32_t wq, dq;
          if (projection.ObserveFree(p.squaredNorm(), wq, dq)) Add(x + vps * (y + vps * z), wq, dq);
        }
      }
    }
  }

  // A small mixed cube: all voxels projected at once, then looked up one by one.
  void MixedVoxels(int32_t x0, int32_t y0, int32_t z0, int32_t side) {
    // Room for a leaf cube rounded up to whole lane groups.
    constexpr int32_t kMax = (kLeafSide * kLeafSide * kLeafSide + kLanes - 1) / kLanes * kLanes;
    alignas(64) float x[kMax], y[kMax], z[kMax];
    alignas(64) float d2[kMax], d[kMax], ur[kMax], uc[kMax], weight[kMax];
    int32_t linear[kMax];
    int32_t n = 0;
    for (int32_t k = z0; k < z0 + side; ++k) {
      for (int32_t j = y0; j < y0 + side; ++j) {
        const Eigen::Vector3f row_start =
            p0 + static_cast<float>(j) * ay + static_cast<float>(k) * az;
        for (int32_t i = x0; i < x0 + side; ++i, ++n) {
          const Eigen::Vector3f p = row_start + static_cast<float>(i) * ax;
          x[n] = p.x();
          y[n] = p.y();
          z[n] = p.z();
          linear[n] = i + vps * (j + vps * k);
        }
      }
    }
    for (int32_t i = n; i % kLanes != 0; ++i) x[i] = y[i] = z[i] = 0.0f;  // unused lanes
    for (int32_t i = 0; i < n; i += kLanes) {
      projection.Project(x + i, y + i, z + i, d2 + i, d + i, ur + i, uc + i, weight + i);
    }
    for (int32_t i = 0; i < n; ++i) {
      int32_t wq, dq;
      if (projection.Observe(d2[i], d[i], ur[i], uc[i], weight[i], wq, dq)) {
        Add(linear[i], wq, dq);
      }
    }
  }

  void Add(int32_t linear, int32_t wq, int32_t dq) {
    TsdfVoxel& v = block.at(linear);
    const bool was_observed = v.observations > 0;
    v.weighted_distance += sign * static_cast<int64_t>(wq) * dq;
    v.weight += sign * wq;
    v.observations += sign;
    const bool is_observed = v.observations > 0;
    used_delta += static_cast<int32_t>(is_observed) - static_cast<int32_t>(was_observed);
    ++updates;
  }
};

// A set of block indices: flags over the box the rays can reach when it is small (the usual
// case: a few hundred blocks, in IndexLess order for free), a hash set otherwise.
class BlockSet {
 public:
  BlockSet(const BlockIndex& lo, const BlockIndex& hi)
      : lo_(lo), size_(hi - lo + BlockIndex::Ones()) {
    const int64_t volume = static_cast<int64_t>(size_.x()) * size_.y() * size_.z();
    if (volume <= kMaxDenseBlocks) flags_.assign(static_cast<size_t>(volume), 0);
  }

  void Insert(const BlockIndex& b) {
    if (flags_.empty()) {
      sparse_.insert(b);
      return;
    }
    const BlockIndex i = b - lo_;
    // Rays end within the box; a rounding step past its face must not wrap around.
    if ((i.array() < 0).any() || (i.array() >= size_.array()).any()) {
      sparse_.insert(b);
      return;
    }
    flags_[(static_cast<size_t>(i.z()) * size_.y() + i.y()) * size_.x() + i.x()] = 1;
  }

  // In IndexLess order.
  std::vector<BlockIndex> Sorted() const {
    std::vector<BlockIndex> out(sparse_.begin(), sparse_.end());
    size_t i = 0;
    for (int32_t z = 0; z < size_.z(); ++z) {
      for (int32_t y = 0; y < size_.y(); ++y) {
        for (int32_t x = 0; x < size_.x(); ++x, ++i) {
          if (i < flags_.size() && flags_[i]) out.push_back(lo_ + BlockIndex(x, y, z));
        }
      }
    }
    std::sort(out.begin(), out.end(), IndexLess);
    return out;
  }

 private:
  static constexpr int64_t kMaxDenseBlocks = 1 << 20;

  BlockIndex lo_;
  BlockIndex size_;
  std::vector<uint8_t> flags_;
  std::unordered_set<BlockIndex, IndexHash> sparse_;
};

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
  const Eigen::Vector3d origin = T_L_S.translation();
  const Eigen::Matrix3d R = T_L_S.rotation();
  const double inv_block = 1.0 / grid.block_size();
  const Eigen::Vector3d o = origin * inv_block;  // in block units
  // Every ray ends within max_ray_m of the origin.
  const Eigen::Vector3d reach = Eigen::Vector3d::Constant(config_.max_ray_m * inv_block);
  BlockSet touched((o - reach).array().floor().cast<int32_t>(),
                   (o + reach).array().floor().cast<int32_t>());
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
      touched.Insert(b);
      int guard = std::abs(end.x() - b.x()) + std::abs(end.y() - b.y()) + std::abs(end.z() - b.z());
      while (guard-- > 0) {
        int k = 0;
        if (t_max[1] < t_max[k]) k = 1;
        if (t_max[2] < t_max[k]) k = 2;
        if (t_max[k] > 1.0) break;
        b[k] += step[k];
        t_max[k] += t_delta[k];
        touched.Insert(b);
      }
    }
  }
  return touched.Sorted();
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
  // Per thread, because Apply may run concurrently on one integrator.
  thread_local std::vector<float> bounds_storage;
  const RangeBounds bounds(image, bounds_storage);
  ScanProjection projection;
  projection.min2 = static_cast<float>(config_.min_ray_m * config_.min_ray_m);
  projection.max2 = static_cast<float>(config_.max_ray_m * config_.max_ray_m);
  projection.min_ray = static_cast<float>(config_.min_ray_m);
  projection.max_ray = static_cast<float>(config_.max_ray_m);
  projection.tau = static_cast<float>(config_.truncation_m);
  projection.half_tau = 0.5f * projection.tau;
  projection.discontinuity_ratio = static_cast<float>(config_.discontinuity_range_fraction);
  projection.K = static_cast<float>(WeightConstant(grid.voxel_size()));
  projection.e_min = static_cast<float>(elevation_min_rad_);
  projection.inv_e = static_cast<float>(1.0 / elevation_step_rad_);
  projection.inv_a = static_cast<float>(1.0 / azimuth_step_rad_);
  projection.rows = image.rows;
  projection.cols = image.columns;
  projection.px = image.range_m.data();
  projection.bounds = &bounds;
  const Eigen::Vector3f ax = R_S_L.col(0) * vs, ay = R_S_L.col(1) * vs, az = R_S_L.col(2) * vs;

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
    BlockUpdate update{projection, (T_S_L * c0).cast<float>(), ax, ay, az, vs, vps, sign, *block};
    update.Cube(0, 0, 0, vps);
    block->used += update.used_delta;
    updates[i] = update.updates;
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
