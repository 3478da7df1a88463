#include "synthetic_maps.h"

#include <cmath>
#include <cstdint>

namespace glocal::frontiers::test {

voxel::TsdfVoxel Observed(double distance_m) {
  voxel::TsdfVoxel v;
  v.observations = 1;
  v.weight = voxel::kWeightScale;
  v.weighted_distance =
      std::llround(distance_m * voxel::kDistanceScale) * int64_t{voxel::kWeightScale};
  return v;
}

void SetVoxel(voxel::TsdfLayer& layer, const voxel::VoxelIndex& v, const voxel::TsdfVoxel& value) {
  const voxel::Grid& grid = layer.grid();
  voxel::TsdfBlock& block = layer.Allocate(grid.BlockOf(v));
  voxel::TsdfVoxel& slot = block.at(grid.Linear(grid.LocalOf(v)));
  block.used += static_cast<int32_t>(value.observed()) - static_cast<int32_t>(slot.observed());
  slot = value;
}

voxel::TsdfLayer MakeTsdf(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi,
                          const FreeShape& free, bool reverse_order, const FreeShape& observed) {
  voxel::TsdfLayer tsdf{voxel::LayerConfig{}};
  const auto is_wall = [&](const voxel::VoxelIndex& v) {
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (free(v + Eigen::Vector3i(dx, dy, dz))) return true;
        }
      }
    }
    return false;
  };
  for (int k = 0; k <= hi.z() - lo.z() + 2; ++k) {
    const int z = reverse_order ? hi.z() + 1 - k : lo.z() - 1 + k;
    for (int y = lo.y() - 1; y <= hi.y() + 1; ++y) {
      for (int x = lo.x() - 1; x <= hi.x() + 1; ++x) {
        const voxel::VoxelIndex v(x, y, z);
        if (observed && !observed(v)) continue;
        if (free(v)) {
          SetVoxel(tsdf, v, Observed(0.3));
        } else if (is_wall(v)) {
          SetVoxel(tsdf, v, Observed(0.0));
        }
      }
    }
  }
  return tsdf;
}

voxel::EsdfLayer MakeEsdf(const voxel::TsdfLayer& tsdf, bool conservative) {
  voxel::EsdfConfig config;
  config.conservative = conservative;
  voxel::EsdfLayer esdf{tsdf.config()};
  voxel::EsdfIntegrator(config).Update(tsdf, esdf);
  return esdf;
}

voxel::EsdfLayer MakeEsdf(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi,
                          const FreeShape& free) {
  return MakeEsdf(MakeTsdf(lo, hi, free));
}

FreeShape InBox(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) {
  return [lo, hi](const voxel::VoxelIndex& v) {
    return (v.array() >= lo.array()).all() && (v.array() <= hi.array()).all();
  };
}

}  // namespace glocal::frontiers::test
