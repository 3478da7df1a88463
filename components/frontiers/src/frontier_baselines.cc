#include "glocal/frontiers/frontier_baselines.h"

#include <algorithm>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "glocal/common/result.h"

namespace glocal::frontiers {

namespace {

// Calls f(v_O, linear_M) for every O voxel whose centre falls in block b_M of a submap at T_O_M.
template <class F>
void ForEachVoxelOfBlockInO(const voxel::Grid& grid, const Transform& T_O_M, const Transform& T_M_O,
                            const voxel::BlockIndex& b_M, F&& f) {
  const Eigen::Vector3d origin = grid.BlockOrigin(b_M);
  const double bs = grid.block_size();
  Eigen::AlignedBox3d box_O;
  for (int c = 0; c < 8; ++c) {
    box_O.extend(T_O_M * (origin + Eigen::Vector3d((c & 1) ? bs : 0.0, (c & 2) ? bs : 0.0,
                                                   (c & 4) ? bs : 0.0)));
  }
  const voxel::VoxelIndex lo = grid.VoxelOf(box_O.min()), hi = grid.VoxelOf(box_O.max());
  for (int32_t z = lo.z(); z <= hi.z(); ++z) {
    for (int32_t y = lo.y(); y <= hi.y(); ++y) {
      for (int32_t x = lo.x(); x <= hi.x(); ++x) {
        const voxel::VoxelIndex v_O(x, y, z);
        const voxel::VoxelIndex v_M = grid.VoxelOf(T_M_O * grid.Center(v_O));
        if (grid.BlockOf(v_M) != b_M) continue;
        f(v_O, grid.Linear(grid.LocalOf(v_M)));
      }
    }
  }
}

void Accumulate(voxel::TsdfVoxel& sum, const voxel::TsdfVoxel& v) {
  if (__builtin_add_overflow(sum.weighted_distance, v.weighted_distance, &sum.weighted_distance) ||
      __builtin_add_overflow(sum.weight, v.weight, &sum.weight) ||
      __builtin_add_overflow(sum.observations, v.observations, &sum.observations)) {
    Die("frontier baseline: fused TSDF sums overflow");
  }
}

// Unknown voxels 26-adjacent to the free ones; IndexLess order, distinct.
template <class IsUnknown>
std::vector<voxel::VoxelIndex> FrontierVoxels(const std::vector<voxel::VoxelIndex>& free,
                                              IsUnknown&& is_unknown) {
  std::vector<voxel::VoxelIndex> out;
  for (const voxel::VoxelIndex& v : free) {
    for (int32_t dz = -1; dz <= 1; ++dz) {
      for (int32_t dy = -1; dy <= 1; ++dy) {
        for (int32_t dx = -1; dx <= 1; ++dx) {
          const voxel::VoxelIndex n = v + voxel::VoxelIndex(dx, dy, dz);
          if (is_unknown(n)) out.push_back(n);
        }
      }
    }
  }
  std::sort(out.begin(), out.end(), voxel::IndexLess);
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// Drops what `also_observed` sees and clusters the rest.
FrontierSet Clustered(const std::vector<voxel::VoxelIndex>& frontier, const voxel::Grid& grid,
                      int32_t min_voxels, const ObservedView* also_observed) {
  FrontierSet out;
  out.candidates = frontier.size();
  std::vector<voxel::VoxelIndex> active = frontier;
  if (also_observed != nullptr) {
    std::erase_if(active, [&](const voxel::VoxelIndex& v) {
      return also_observed->Observed(grid.Center(v));
    });
  }
  out.active = active.size();
  for (const auto& group : RegionGrow(active, min_voxels, out.small_clusters)) {
    out.clusters.push_back(ToCluster(group, grid));
  }
  return out;
}

const Pose4Dof& PoseOf(const std::map<uint32_t, Pose4Dof>& poses, uint32_t id) {
  const auto it = poses.find(id);
  if (it == poses.end()) Die("frontier baseline: no pose for submap " + std::to_string(id));
  return it->second;
}

}  // namespace

FrontierSet MergedFrontiers(const std::map<uint32_t, const voxel::Submap*>& submaps,
                            const std::map<uint32_t, Pose4Dof>& poses,
                            const FrontierTrackerConfig& config,
                            const ObservedView* also_observed) {
  const voxel::Grid grid(config.layer);
  voxel::TsdfLayer fused(config.layer);
  for (const auto& [id, s] : submaps) {
    const Transform T_O_M = PoseOf(poses, id).ToTransform();
    const Transform T_M_O = T_O_M.inverse();
    for (const voxel::BlockIndex& b_M : s->tsdf.SortedBlocks()) {
      const voxel::TsdfBlock& block = *s->tsdf.Find(b_M);
      if (block.used == 0) continue;
      ForEachVoxelOfBlockInO(grid, T_O_M, T_M_O, b_M, [&](const voxel::VoxelIndex& v_O, int32_t i) {
        const voxel::TsdfVoxel& src = block.at(i);
        if (!src.observed()) return;
        voxel::TsdfBlock& dst = fused.Allocate(grid.BlockOf(v_O));
        Accumulate(dst.at(grid.Linear(grid.LocalOf(v_O))), src);
      });
    }
  }
  const float free_distance = static_cast<float>(config.candidates.free_distance_m);
  std::vector<voxel::VoxelIndex> free;
  for (const voxel::BlockIndex& b : fused.SortedBlocks()) {
    const voxel::TsdfBlock& block = *fused.Find(b);
    for (int32_t i = 0; i < grid.voxels_per_block(); ++i) {
      if (voxel::StateOf(block.at(i), free_distance) == voxel::VoxelState::kFree) {
        free.push_back(grid.GlobalOf(b, grid.Unlinear(i)));
      }
    }
  }
  const auto unknown = [&](const voxel::VoxelIndex& v) {
    const voxel::TsdfVoxel* voxel = fused.FindVoxel(v);
    return voxel == nullptr || !voxel->observed();
  };
  return Clustered(FrontierVoxels(free, unknown), grid, config.min_cluster_voxels, also_observed);
}

FrontierSet SubmapFrontierSearch(const std::map<uint32_t, const voxel::Submap*>& submaps,
                                 const std::map<uint32_t, Pose4Dof>& poses,
                                 const voxel::SpatialIndex& index,
                                 const FrontierTrackerConfig& config,
                                 const ObservedView* also_observed) {
  const voxel::Grid grid(config.layer);
  std::map<uint32_t, Transform> T_M_O;
  for (const auto& [id, s] : submaps) T_M_O.emplace(id, PoseOf(poses, id).ToTransform().inverse());
  const float free_distance = static_cast<float>(config.candidates.free_distance_m);
  std::unordered_map<voxel::VoxelIndex, voxel::VoxelState, voxel::IndexHash> memo;
  // The state of an O voxel from every submap the index lists there, combined as the fused
  // TSDF would combine them.
  const auto state_at = [&](const voxel::VoxelIndex& v_O) {
    const auto known = memo.find(v_O);
    if (known != memo.end()) return known->second;
    const Eigen::Vector3d c_O = grid.Center(v_O);
    voxel::TsdfVoxel sum;
    for (uint32_t id : index.SubmapsAt(c_O)) {
      const auto s = submaps.find(id);
      if (s == submaps.end()) continue;
      const voxel::TsdfVoxel* v = s->second->tsdf.FindVoxel(grid.VoxelOf(T_M_O.at(id) * c_O));
      if (v != nullptr && v->observed()) Accumulate(sum, *v);
    }
    const voxel::VoxelState state = voxel::StateOf(sum, free_distance);
    memo.emplace(v_O, state);
    return state;
  };
  std::unordered_set<voxel::VoxelIndex, voxel::IndexHash> seen;
  std::vector<voxel::VoxelIndex> free;
  for (const auto& [id, s] : submaps) {
    const Transform T_O_M = PoseOf(poses, id).ToTransform();
    for (const voxel::BlockIndex& b_M : s->tsdf.SortedBlocks()) {
      const voxel::TsdfBlock& block = *s->tsdf.Find(b_M);
      if (block.used == 0) continue;
      ForEachVoxelOfBlockInO(grid, T_O_M, T_M_O.at(id), b_M,
                             [&](const voxel::VoxelIndex& v_O, int32_t i) {
                               if (!block.at(i).observed() || !seen.insert(v_O).second) return;
                               if (state_at(v_O) == voxel::VoxelState::kFree) free.push_back(v_O);
                             });
    }
  }
  std::sort(free.begin(), free.end(), voxel::IndexLess);
  const std::vector<voxel::VoxelIndex> frontier = FrontierVoxels(
      free, [&](const voxel::VoxelIndex& v) { return state_at(v) == voxel::VoxelState::kUnknown; });
  return Clustered(frontier, grid, config.min_cluster_voxels, also_observed);
}

}  // namespace glocal::frontiers
