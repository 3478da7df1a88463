#pragma once

// A finished submap as the global map keeps it: the frozen TSDF from the sliding window plus
// what every later question needs, computed once on arrival (off the receive path) and never
// again: its ESDF, its TSDF distances in compact form (registration), its isosurface and
// normals (registration and loop-closure points), the bounds of its observed space and a compact
// observed-voxel mask (1 bit per voxel).

#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "glocal/common/config.h"
#include "glocal/voxel/esdf.h"
#include "glocal/voxel/grid.h"
#include "glocal/voxel/submap.h"

namespace glocal::submaps {

struct SubmapProcessingConfig {
  voxel::EsdfConfig esdf;
  // Isosurface points: marching-cubes vertices of voxels with at least this TSDF weight.
  double surface_min_weight = 1.0;

  template <class V>
  void VisitFields(V& v) {
    v("esdf", esdf, "each submap's ESDF, computed once on arrival");
    v("surface_min_weight", surface_min_weight,
      "isosurface points come from voxels with at least this TSDF weight");
  }
  void Validate(ConfigErrors& e) const;
};

// One bit per voxel of a block (Grid::Linear order): observed or not.
class ObservedBits {
 public:
  explicit ObservedBits(int32_t voxels_per_block) : words_((voxels_per_block + 63) / 64, 0) {}
  bool test(int32_t i) const { return (words_[i >> 6] >> (i & 63)) & 1u; }
  void set(int32_t i) { words_[i >> 6] |= uint64_t{1} << (i & 63); }
  int32_t count() const;
  const std::vector<uint64_t>& words() const { return words_; }
  bool operator==(const ObservedBits&) const = default;

 private:
  std::vector<uint64_t> words_;
};

struct ProcessedSubmap {
  voxel::Submap submap;   // id, time span, odometry poses, TSDF in M
  voxel::EsdfLayer esdf;  // in M
  // The TSDF's observed distances alone (4 bytes a voxel), which surface registration reads.
  voxel::DistanceLayer distances{voxel::LayerConfig{}};
  // Isosurface vertices in M, deduplicated, in a fixed order (blocks in IndexLess order).
  std::vector<Eigen::Vector3f> surface_M;
  // The outward surface normal at each of them (SurfaceNormal of the TSDF; nullopt where it has
  // none): registration samples its points from these at every problem build.
  std::vector<std::optional<Eigen::Vector3d>> surface_normals_M;
  // Axis-aligned bounds in M of the observed voxels' cubes (empty when nothing is observed).
  Eigen::AlignedBox3f observed_bounds_M;
  // Blocks with at least one observed voxel, IndexLess order, and their observed voxels.
  std::map<voxel::BlockIndex, ObservedBits, decltype(&voxel::IndexLess)> observed{
      &voxel::IndexLess};

  uint32_t id() const { return submap.id; }
  const voxel::Grid& grid() const { return submap.tsdf.grid(); }
  bool Observed(const voxel::VoxelIndex& v_M) const;
  // The keys of `observed` (what the spatial index covers).
  std::vector<voxel::BlockIndex> ObservedBlocks() const;
  // The sensor's odometry pose at `stamp` by zeroth-order hold over the submap's scans (the
  // latest scan at or before it); nullopt outside [start, end].
  std::optional<Transform> SensorPoseAt(SimTime stamp) const;
  SimTime middle_stamp() const;
};

// Computes the derived data. The config must be valid (ValidateConfig); an invalid one aborts.
ProcessedSubmap ProcessSubmap(voxel::Submap submap, const SubmapProcessingConfig& config);

}  // namespace glocal::submaps
