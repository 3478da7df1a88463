#include "glocal/voxel/grid.h"

#include <bit>
#include <string>

#include "glocal/common/result.h"

namespace glocal::voxel {

void LayerConfig::Validate(ConfigErrors& e) const {
  e.Check(voxel_size_m > 0.0 && voxel_size_m <= 10.0, "voxel_size_m", voxel_size_m,
          "must be in (0, 10]");
  e.Check(voxels_per_side >= 2 && voxels_per_side <= 64 &&
              (voxels_per_side & (voxels_per_side - 1)) == 0,
          "voxels_per_side", voxels_per_side, "must be a power of two in [2, 64]");
}

Grid::Grid(const LayerConfig& config)
    : voxel_size_(config.voxel_size_m),
      inv_voxel_size_(1.0 / config.voxel_size_m),
      vps_(config.voxels_per_side),
      shift_(std::countr_zero(static_cast<uint32_t>(config.voxels_per_side))) {
  if (vps_ < 2 || vps_ > 64 || std::popcount(static_cast<uint32_t>(vps_)) != 1) {
    Die("voxel grid: voxels_per_side " + std::to_string(vps_) +
        " must be a power of two in [2, 64]");
  }
}

}  // namespace glocal::voxel
