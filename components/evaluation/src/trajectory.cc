#include "glocal/evaluation/trajectory.h"

#include <algorithm>
#include <bit>
#include <cmath>

namespace glocal::evaluation {

namespace {

constexpr uint64_t kFnvPrime = 0x100000001b3ULL;

uint64_t HashU64(uint64_t hash, uint64_t value) {
  for (int byte = 0; byte < 8; ++byte) {
    hash ^= (value >> (8 * byte)) & 0xffu;
    hash *= kFnvPrime;
  }
  return hash;
}

uint64_t HashDouble(uint64_t hash, double value) {
  return HashU64(hash, std::bit_cast<uint64_t>(value));
}

}  // namespace

double SignedYawError(const TrajectorySample& sample) {
  return WrapAngle(sample.estimate_O.yaw() - sample.true_W.yaw());
}

Vector3 PositionError(const TrajectorySample& sample) {
  return sample.estimate_O.position() - sample.true_W.position();
}

bool TrajectoryMetrics::Add(SimTime t, const Pose4Dof& true_W, const Pose4Dof& estimate_O) {
  if (!samples_.empty() && t < samples_.back().t) return false;
  TrajectorySample sample{t, true_W, estimate_O, 0.0};
  if (!samples_.empty()) {
    sample.distance_m =
        samples_.back().distance_m + (true_W.position() - samples_.back().true_W.position()).norm();
  }
  max_position_error_m_ = std::max(max_position_error_m_, PositionError(sample).norm());
  max_yaw_error_rad_ = std::max(max_yaw_error_rad_, std::abs(SignedYawError(sample)));
  hash_ = HashU64(hash_, static_cast<uint64_t>(t.nanoseconds()));
  hash_ = HashDouble(hash_, true_W.position().x());
  hash_ = HashDouble(hash_, true_W.position().y());
  hash_ = HashDouble(hash_, true_W.position().z());
  hash_ = HashDouble(hash_, true_W.yaw());
  samples_.push_back(sample);
  return true;
}

double TrajectoryMetrics::position_error_m() const {
  return samples_.empty() ? 0.0 : PositionError(samples_.back()).norm();
}

double TrajectoryMetrics::yaw_error_rad() const {
  return samples_.empty() ? 0.0 : std::abs(SignedYawError(samples_.back()));
}

std::optional<std::pair<size_t, double>> TrajectoryMetrics::Locate(double distance_m) const {
  if (samples_.empty() || std::isnan(distance_m)) return std::nullopt;
  if (distance_m <= samples_.front().distance_m) return std::pair<size_t, double>{0, 1.0};
  // Distances never decrease, so the first sample at or beyond distance_m is a binary search.
  const auto it =
      std::lower_bound(samples_.begin(), samples_.end(), distance_m,
                       [](const TrajectorySample& s, double d) { return s.distance_m < d; });
  if (it == samples_.end()) return std::nullopt;
  const size_t i = static_cast<size_t>(it - samples_.begin());
  const double d0 = samples_[i - 1].distance_m;
  const double d1 = samples_[i].distance_m;  // d0 < distance_m <= d1
  return std::pair<size_t, double>{i, (distance_m - d0) / (d1 - d0)};
}

std::optional<double> TrajectoryMetrics::position_error_at_m(double distance_m) const {
  const auto located = Locate(distance_m);
  if (!located) return std::nullopt;
  const auto [i, w] = *located;
  if (i == 0) return PositionError(samples_[0]).norm();
  const Vector3 e0 = PositionError(samples_[i - 1]);
  const Vector3 e1 = PositionError(samples_[i]);
  return ((1.0 - w) * e0 + w * e1).norm();
}

std::optional<double> TrajectoryMetrics::yaw_error_at_m(double distance_m) const {
  const auto located = Locate(distance_m);
  if (!located) return std::nullopt;
  const auto [i, w] = *located;
  if (i == 0) return std::abs(SignedYawError(samples_[0]));
  const double e0 = SignedYawError(samples_[i - 1]);
  // Unwrapped against e0 so that interpolating across +-pi takes the short way.
  const double e1 = e0 + WrapAngle(SignedYawError(samples_[i]) - e0);
  return std::abs(WrapAngle((1.0 - w) * e0 + w * e1));
}

}  // namespace glocal::evaluation
