#include "glocal/evaluation/grid.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <string>

#include "check.h"

namespace glocal::evaluation {

namespace {

// Voxels on one axis of extent [lo, hi]: those whose centre lo + (i + 1/2) s is <= hi, computed
// with the same expression Center() uses so that the two never disagree by rounding.
int64_t AxisCount(double lo, double hi, double s) {
  int64_t n = static_cast<int64_t>(std::floor((hi - lo) / s + 0.5));
  if (n < 0) n = 0;
  while (lo + (static_cast<double>(n) + 0.5) * s <= hi) ++n;
  while (n > 0 && lo + (static_cast<double>(n - 1) + 0.5) * s > hi) --n;
  return n;
}

}  // namespace

Status GridIndex::Check(const Eigen::AlignedBox3d& box, double voxel_size_m) {
  if (!(voxel_size_m > 0.0) || !std::isfinite(voxel_size_m)) {
    return Error{"voxel size " + std::to_string(voxel_size_m) + " m must be finite and > 0"};
  }
  if (!box.min().allFinite() || !box.max().allFinite() || box.isEmpty()) {
    return Error{"task box must be finite and non-empty (min <= max on every axis)"};
  }
  const Vector3 extent = box.sizes() / voxel_size_m;
  if ((extent.array() > static_cast<double>(kMaxVoxelsPerAxis)).any()) {
    return Error{"task box spans more than " + std::to_string(kMaxVoxelsPerAxis) +
                 " voxels on an axis"};
  }
  uint64_t total = 1;
  for (int k = 0; k < 3; ++k) {
    const int64_t n = AxisCount(box.min()[k], box.max()[k], voxel_size_m);
    if (n < 1) {
      return Error{"task box is thinner than half a voxel on axis " + std::to_string(k) +
                   ", so no voxel centre lies inside it"};
    }
    total *= static_cast<uint64_t>(n);
  }
  if (total > kMaxVoxels) {
    return Error{"task box holds " + std::to_string(total) + " voxels, more than the limit " +
                 std::to_string(kMaxVoxels)};
  }
  return Status::Ok();
}

GridIndex::GridIndex(const Eigen::AlignedBox3d& box, double voxel_size_m)
    : box_(box), voxel_size_m_(voxel_size_m) {
  if (Status status = Check(box, voxel_size_m); !status.ok())
    Die("evaluation::GridIndex: " + status.reason());
  for (int k = 0; k < 3; ++k) {
    dims_[k] = static_cast<int>(AxisCount(box.min()[k], box.max()[k], voxel_size_m));
  }
  size_ = static_cast<uint64_t>(dims_.x()) * static_cast<uint64_t>(dims_.y()) *
          static_cast<uint64_t>(dims_.z());
}

Eigen::AlignedBox3d GridIndex::VoxelBounds() const {
  return Eigen::AlignedBox3d(box_.min(), box_.min() + dims_.cast<double>() * voxel_size_m_);
}

std::optional<uint64_t> GridIndex::Linear(const Eigen::Vector3i& index) const {
  if (!Contains(index)) return std::nullopt;
  return LinearUnchecked(index);
}

Eigen::Vector3i GridIndex::FromLinear(uint64_t linear) const {
  GLOCAL_EVAL_CHECK(linear < size_, "linear index " << linear << " outside " << size_);
  const uint64_t nx = static_cast<uint64_t>(dims_.x());
  const uint64_t ny = static_cast<uint64_t>(dims_.y());
  return Eigen::Vector3i(static_cast<int>(linear % nx), static_cast<int>((linear / nx) % ny),
                         static_cast<int>(linear / (nx * ny)));
}

Eigen::Vector3i GridIndex::IndexOf(const Vector3& p) const {
  Eigen::Vector3i index;
  for (int k = 0; k < 3; ++k) {
    // Clamped before the cast so far-away (or non-finite) points stay well defined.
    const double f = std::floor((p[k] - box_.min()[k]) / voxel_size_m_);
    const double clamped =
        std::isnan(f) ? -1.0 : std::clamp(f, -1.0, static_cast<double>(dims_[k]));
    index[k] = static_cast<int>(clamped);
  }
  return index;
}

Vector3 GridIndex::Center(const Eigen::Vector3i& index) const {
  return box_.min() + (index.cast<double>().array() + 0.5).matrix() * voxel_size_m_;
}

bool GridIndex::operator==(const GridIndex& other) const {
  return box_.min() == other.box_.min() && box_.max() == other.box_.max() &&
         voxel_size_m_ == other.voxel_size_m_;
}

uint64_t VoxelBitset::Count() const {
  uint64_t count = 0;
  for (uint64_t w : words_) count += static_cast<uint64_t>(std::popcount(w));
  return count;
}

uint64_t VoxelBitset::CountAnd(const VoxelBitset& other) const {
  GLOCAL_EVAL_CHECK(size_ == other.size_, "bitsets of " << size_ << " and " << other.size_);
  uint64_t count = 0;
  for (size_t i = 0; i < words_.size(); ++i) {
    count += static_cast<uint64_t>(std::popcount(words_[i] & other.words_[i]));
  }
  return count;
}

}  // namespace glocal::evaluation
