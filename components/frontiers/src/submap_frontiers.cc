#include "glocal/frontiers/submap_frontiers.h"

#include <algorithm>
#include <cmath>

#include "glocal/common/result.h"

namespace glocal::frontiers {

void CandidateConfig::Validate(ConfigErrors& e) const {
  e.Check(std::isfinite(free_distance_m), "free_distance_m", free_distance_m, "must be finite");
}

ObservedMask::ObservedMask(const voxel::TsdfLayer& layer) : grid_(layer.config()) {
  const int32_t voxels = grid_.voxels_per_block();
  const double vs = grid_.voxel_size();
  for (const voxel::BlockIndex& b : layer.SortedBlocks()) {
    const voxel::TsdfBlock& block = *layer.Find(b);
    std::vector<uint64_t> words((voxels + 63) / 64, 0);
    bool any = false;
    for (int32_t i = 0; i < voxels; ++i) {
      if (!block.at(i).observed()) continue;
      words[i >> 6] |= uint64_t{1} << (i & 63);
      any = true;
      const Eigen::Vector3d corner = grid_.GlobalOf(b, grid_.Unlinear(i)).cast<double>() * vs;
      bounds_.extend(corner);
      bounds_.extend(corner + Eigen::Vector3d::Constant(vs));
    }
    if (!any) continue;
    blocks_.push_back(b);
    bits_.emplace(b, std::move(words));
  }
}

bool ObservedMask::Observed(const voxel::VoxelIndex& v) const { return Lookup(*this).Observed(v); }

bool ObservedMask::Lookup::Observed(const voxel::VoxelIndex& v) {
  const voxel::BlockIndex b = mask_->grid_.BlockOf(v);
  if (!have_block_ || b != block_) {
    const auto it = mask_->bits_.find(b);
    words_ = it == mask_->bits_.end() ? nullptr : it->second.data();
    block_ = b;
    have_block_ = true;
  }
  if (words_ == nullptr) return false;
  const int32_t i = mask_->grid_.Linear(mask_->grid_.LocalOf(v));
  return (words_[i >> 6] >> (i & 63)) & 1u;
}

size_t ObservedMask::MemoryBytes() const {
  size_t words = 0;
  for (const auto& [b, w] : bits_) words += w.size();
  return words * sizeof(uint64_t) + blocks_.size() * sizeof(voxel::BlockIndex);
}

std::vector<voxel::VoxelIndex> ComputeCandidates(const voxel::TsdfLayer& layer,
                                                 const CandidateConfig& config) {
  const float free_distance = static_cast<float>(config.free_distance_m);
  return CandidatesOf(layer, [free_distance](const voxel::TsdfVoxel& v) {
    return v.observed() && v.distance_m() > free_distance;
  });
}

SubmapFrontiers ComputeSubmapFrontiers(const voxel::Submap& submap, const CandidateConfig& config) {
  const ConfigErrors errors = ValidateConfig(config, "candidates");
  if (!errors.ok()) Die("invalid CandidateConfig:\n" + errors.ToString());
  return SubmapFrontiers{.id = submap.id,
                         .T_O_M_odometry = submap.T_O_M,
                         .observed = ObservedMask(submap.tsdf),
                         .candidates_M = ComputeCandidates(submap.tsdf, config)};
}

}  // namespace glocal::frontiers
