#pragma once

// The voxel types of the maps.
//
// TSDF voxels keep exact integer sums instead of a running float average: each observation adds
// a quantized weight w_q and w_q * d_q (d_q the quantized truncated signed distance). Integer
// addition is exact and commutative, so removing an observation (de-integration) restores the
// voxel bit for bit, whatever happened in between and in whatever order; distance and weight
// are derived only when read. With kWeightScale 2^10 and kDistanceScale 2^14 a voxel takes
// ~40 000 maximal observations before its weight sum could overflow (the window caps scans).

#include <cmath>
#include <cstdint>
#include <limits>

#include "glocal/voxel/layer.h"

namespace glocal::voxel {

inline constexpr int32_t kWeightScale = 1 << 10;    // weight quantum 1/1024
inline constexpr int32_t kDistanceScale = 1 << 14;  // distance quantum 1/16384 m

struct TsdfVoxel {
  int64_t weighted_distance = 0;  // sum of w_q * d_q
  int32_t weight = 0;             // sum of w_q
  int32_t observations = 0;       // number of observations; 0 = never observed (unknown)

  bool observed() const { return observations > 0; }
  float distance_m() const {
    return weight > 0 ? static_cast<float>(static_cast<double>(weighted_distance) /
                                           (static_cast<double>(weight) * kDistanceScale))
                      : 0.0f;
  }
  float weight_value() const { return static_cast<float>(weight) / kWeightScale; }
  bool operator==(const TsdfVoxel&) const = default;
};

// Observation state of a voxel, shared by TSDF and ESDF queries.
enum class VoxelState : uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

// Unknown: never observed; occupied: observed with a distance at or below occupied_distance_m
// (the surface band and everything observed behind it); free otherwise.
inline VoxelState StateOf(const TsdfVoxel& v, float occupied_distance_m) {
  if (!v.observed()) return VoxelState::kUnknown;
  return v.distance_m() <= occupied_distance_m ? VoxelState::kOccupied : VoxelState::kFree;
}

struct EsdfVoxel {
  // Euclidean distance from the voxel centre to the nearest occupied voxel centre, clamped to
  // the ESDF's max distance; 0 for occupied voxels. Unknown space counts as free here
  // (optimistic).
  float distance_m = 0.0f;
  // The same with unknown voxels counted as obstacles (conservative).
  float conservative_distance_m = 0.0f;
  VoxelState state = VoxelState::kUnknown;
  bool operator==(const EsdfVoxel&) const = default;
};

// A TSDF voxel's distance alone, as a reader that only interpolates distances needs it: 4 bytes
// instead of the TsdfVoxel's 16, and no division per read. Surface registration reads 8 of them
// per point at every solver iteration, and its cost is the memory traffic of those reads.
struct DistanceVoxel {
  float value = kUnobserved;  // TsdfVoxel::distance_m(), exactly; NaN: never observed

  static constexpr float kUnobserved = std::numeric_limits<float>::quiet_NaN();
  bool observed() const { return !std::isnan(value); }
  float distance_m() const { return value; }
};

using TsdfLayer = Layer<TsdfVoxel>;
using EsdfLayer = Layer<EsdfVoxel>;
using DistanceLayer = Layer<DistanceVoxel>;
using TsdfBlock = Block<TsdfVoxel>;
using EsdfBlock = Block<EsdfVoxel>;

// The observed distances of a TSDF, block for block (blocks without an observed voxel left out).
DistanceLayer DistancesOf(const TsdfLayer& tsdf);

}  // namespace glocal::voxel
