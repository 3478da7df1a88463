#include "glocal/voxel/voxels.h"

namespace glocal::voxel {

DistanceLayer DistancesOf(const TsdfLayer& tsdf) {
  DistanceLayer out(tsdf.config());
  tsdf.ForEachBlock([&](const TsdfBlock& block) {
    int32_t observed = 0;
    for (const TsdfVoxel& v : block.voxels()) observed += v.observed() ? 1 : 0;
    if (observed == 0) return;
    Block<DistanceVoxel>& copy = out.Allocate(block.index());
    for (size_t i = 0; i < block.size(); ++i) {
      const TsdfVoxel& v = block.voxels()[i];
      if (v.observed()) copy.voxels()[i].value = v.distance_m();
    }
    copy.used = observed;
  });
  return out;
}

}  // namespace glocal::voxel
