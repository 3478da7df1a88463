#include "glocal/submaps/submap_query.h"

#include <string>

#include "glocal/common/result.h"

namespace glocal::submaps {

SubmapLookup LookupIn(const std::map<uint32_t, ProcessedSubmap>& submaps) {
  return [&submaps](uint32_t id) -> const ProcessedSubmap* {
    auto it = submaps.find(id);
    return it == submaps.end() ? nullptr : &it->second;
  };
}

namespace local_map_detail {

void Accumulate(voxel::TsdfVoxel& sum, const voxel::TsdfVoxel& v, int sign) {
  const int64_t wd = sign > 0 ? v.weighted_distance : -v.weighted_distance;
  const int32_t w = sign > 0 ? v.weight : -v.weight;
  const int32_t n = sign > 0 ? v.observations : -v.observations;
  if (__builtin_add_overflow(sum.weighted_distance, wd, &sum.weighted_distance) ||
      __builtin_add_overflow(sum.weight, w, &sum.weight) ||
      __builtin_add_overflow(sum.observations, n, &sum.observations)) {
    Die("local map: combined TSDF sums overflow (" + std::to_string(sum.weight) + " + " +
        std::to_string(w) + " weight, " + std::to_string(sum.observations) + " + " +
        std::to_string(n) + " observations)");
  }
}

}  // namespace local_map_detail

void SubmapQueryConfig::Validate(ConfigErrors& e) const {
  e.Check(std::isfinite(occupied_distance_m), "occupied_distance_m", occupied_distance_m,
          "must be finite");
}

SubmapQuery::SubmapQuery(const voxel::LayerConfig& layer, const SubmapQueryConfig& config,
                         const voxel::SpatialIndex& index,
                         const std::map<uint32_t, Pose4Dof>& poses, SubmapLookup submaps)
    : grid_(layer),
      occupied_distance_m_(static_cast<float>(config.occupied_distance_m)),
      index_(index),
      poses_(poses),
      submaps_(std::move(submaps)) {
  ConfigErrors errors = ValidateConfig(config, "submap_query");
  errors.Merge(ValidateConfig(layer, "layer"));
  if (!errors.ok()) Die("invalid SubmapQuery config:\n" + errors.ToString());
}

const voxel::TsdfVoxel* SubmapQuery::ObservedVoxelIn(uint32_t id,
                                                     const Eigen::Vector3d& c_O) const {
  auto pose = poses_.find(id);
  const ProcessedSubmap* submap = submaps_(id);
  if (pose == poses_.end() || submap == nullptr) {
    Die("SubmapQuery: indexed submap " + std::to_string(id) + " has no " +
        (submap == nullptr ? "submap" : "pose"));
  }
  const voxel::Grid& grid = submap->grid();
  if (grid.voxel_size() != grid_.voxel_size() ||
      grid.voxels_per_side() != grid_.voxels_per_side()) {
    Die("SubmapQuery: submap " + std::to_string(id) + " has another layer config");
  }
  const voxel::VoxelIndex v_M = grid.VoxelOf(OdomToSubmap(pose->second)(c_O));
  return submap->Observed(v_M) ? submap->submap.tsdf.FindVoxel(v_M) : nullptr;
}

voxel::TsdfVoxel SubmapQuery::CombinedVoxelAt(const Eigen::Vector3d& p_O) const {
  const Eigen::Vector3d c_O = grid_.Center(grid_.VoxelOf(p_O));
  voxel::TsdfVoxel sum;
  for (uint32_t id : index_.SubmapsAt(c_O)) {
    if (const voxel::TsdfVoxel* v = ObservedVoxelIn(id, c_O)) {
      local_map_detail::Accumulate(sum, *v, +1);
    }
  }
  return sum;
}

voxel::VoxelState SubmapQuery::StateAt(const Eigen::Vector3d& p_O) const {
  return voxel::StateOf(CombinedVoxelAt(p_O), occupied_distance_m_);
}

bool SubmapQuery::Observed(const Eigen::Vector3d& p_O) const {
  const Eigen::Vector3d c_O = grid_.Center(grid_.VoxelOf(p_O));
  for (uint32_t id : index_.SubmapsAt(c_O)) {
    if (ObservedVoxelIn(id, c_O) != nullptr) return true;
  }
  return false;
}

}  // namespace glocal::submaps
