#include "glocal/submaps/local_area.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <unordered_map>
#include <utility>

#include "glocal/common/parallel.h"

namespace glocal::submaps {
namespace {

// Candidate boxes are widened by this much so that rounding in the corner transform never
// drops a voxel whose centre maps into the block; the exact membership test follows.
constexpr double kBoxPaddingM = 1e-6;

bool SameGrid(const voxel::Grid& a, const voxel::Grid& b) {
  return a.voxel_size() == b.voxel_size() && a.voxels_per_side() == b.voxels_per_side();
}

// The local-area voxels whose centres may map into submap block b_M: those inside the O-frame
// box of its corners. A centre (i + 0.5) * vs lies in [lo, hi] for i in [ceil(lo / vs - 0.5),
// floor(hi / vs - 0.5)].
std::pair<voxel::VoxelIndex, voxel::VoxelIndex> CandidateVoxels(const voxel::Grid& grid,
                                                                const Pose4Dof& T_O_M,
                                                                const voxel::BlockIndex& b_M) {
  const double bs = grid.block_size();
  const Eigen::Vector3d origin_M = grid.BlockOrigin(b_M);
  Eigen::AlignedBox3d box_O;
  for (int corner = 0; corner < 8; ++corner) {
    box_O.extend(T_O_M *
                 (origin_M + Eigen::Vector3d((corner & 1) ? bs : 0.0, (corner & 2) ? bs : 0.0,
                                             (corner & 4) ? bs : 0.0)));
  }
  const double inv_vs = grid.inv_voxel_size();
  return {((box_O.min().array() - kBoxPaddingM) * inv_vs - 0.5).ceil().cast<int32_t>(),
          ((box_O.max().array() + kBoxPaddingM) * inv_vs - 0.5).floor().cast<int32_t>()};
}

}  // namespace

void LocalAreaConfig::Validate(ConfigErrors& e) const {
  e.Check(std::isfinite(reintegrate_translation_m) && reintegrate_translation_m >= 0.0,
          "reintegrate_translation_m", reintegrate_translation_m, "must be finite and >= 0");
  e.Check(std::isfinite(reintegrate_rotation_deg) && reintegrate_rotation_deg >= 0.0 &&
              reintegrate_rotation_deg <= 180.0,
          "reintegrate_rotation_deg", reintegrate_rotation_deg, "must be in [0, 180]");
  e.Check(std::isfinite(window_margin_m) && window_margin_m >= 0.0, "window_margin_m",
          window_margin_m, "must be finite and >= 0");
  e.Check(std::isfinite(occupied_distance_m), "occupied_distance_m", occupied_distance_m,
          "must be finite");
  e.Check(threads >= 1 && threads <= 64, "threads", threads, "must be in [1, 64]");
}

LocalArea::LocalArea(const voxel::LayerConfig& layer, const LocalAreaConfig& config)
    : config_(config), layer_(layer) {
  ConfigErrors errors = ValidateConfig(config, "local_area");
  errors.Merge(ValidateConfig(layer, "layer"));
  if (!errors.ok()) Die("invalid LocalArea config:\n" + errors.ToString());
}

std::vector<uint32_t> LocalArea::OverlapSet(std::span<const voxel::BlockIndex> window_blocks_O,
                                            const voxel::SpatialIndex& index) const {
  const voxel::Grid& grid = layer_.grid();
  const Eigen::Vector3d extent = Eigen::Vector3d::Constant(grid.block_size());
  const Eigen::Vector3d margin = Eigen::Vector3d::Constant(config_.window_margin_m);
  std::vector<Eigen::AlignedBox3d> boxes;
  boxes.reserve(window_blocks_O.size());
  for (const voxel::BlockIndex& b : window_blocks_O) {
    const Eigen::Vector3d origin = grid.BlockOrigin(b);
    boxes.emplace_back(origin - margin, origin + extent + margin);
  }
  return index.SubmapsInBoxes(boxes);
}

bool LocalArea::Moved(const Pose4Dof& from, const Pose4Dof& to) const {
  const double rotation_rad = config_.reintegrate_rotation_deg * std::numbers::pi / 180.0;
  return (to.position() - from.position()).norm() > config_.reintegrate_translation_m ||
         std::abs(WrapAngle(to.yaw() - from.yaw())) > rotation_rad;
}

Result<LocalAreaUpdate> LocalArea::Update(std::span<const voxel::BlockIndex> window_blocks_O,
                                          const std::map<uint32_t, Pose4Dof>& poses,
                                          const std::map<uint32_t, ProcessedSubmap>& submaps,
                                          const voxel::SpatialIndex& index) {
  return Update(window_blocks_O, poses, LookupIn(submaps), index);
}

Result<LocalAreaUpdate> LocalArea::Update(std::span<const voxel::BlockIndex> window_blocks_O,
                                          const std::map<uint32_t, Pose4Dof>& poses,
                                          const SubmapLookup& submaps,
                                          const voxel::SpatialIndex& index) {
  const std::vector<uint32_t> overlap = OverlapSet(window_blocks_O, index);
  LocalAreaUpdate update;
  // Everything is checked before anything changes, so a failed update leaves the layer intact.
  for (uint32_t id : overlap) {
    auto pose = poses.find(id);
    if (pose == poses.end()) {
      return Error{"local area: submap " + std::to_string(id) +
                   " overlaps the window but has no pose"};
    }
    const ProcessedSubmap* submap = submaps(id);
    if (submap == nullptr) {
      return Error{"local area: submap " + std::to_string(id) +
                   " overlaps the window but is not in the collection"};
    }
    if (!SameGrid(submap->grid(), layer_.grid())) {
      return Error{"local area: submap " + std::to_string(id) + " has voxel size " +
                   std::to_string(submap->grid().voxel_size()) + " m and " +
                   std::to_string(submap->grid().voxels_per_side()) +
                   " voxels per side; the local area has " +
                   std::to_string(layer_.grid().voxel_size()) + " m and " +
                   std::to_string(layer_.grid().voxels_per_side())};
    }
    auto merged = merged_.find(id);
    if (merged == merged_.end()) {
      update.integrated.push_back(id);
    } else if (Moved(merged->second, pose->second)) {
      update.reintegrated.push_back(id);
    }
  }
  for (const auto& [id, pose] : merged_) {
    if (std::binary_search(overlap.begin(), overlap.end(), id)) continue;
    if (submaps(id) == nullptr) {
      return Error{"local area: submap " + std::to_string(id) +
                   " left the window but is no longer in the collection, so it cannot be removed"};
    }
    update.deintegrated.push_back(id);
  }

  std::vector<Op> ops;
  for (uint32_t id : update.deintegrated) ops.push_back({id, merged_.at(id), submaps(id), -1});
  for (uint32_t id : update.reintegrated) {
    ops.push_back({id, merged_.at(id), submaps(id), -1});
    ops.push_back({id, poses.at(id), submaps(id), +1});
  }
  for (uint32_t id : update.integrated) ops.push_back({id, poses.at(id), submaps(id), +1});
  Apply(ops, update);
  for (uint32_t id : update.deintegrated) merged_.erase(id);
  for (uint32_t id : update.reintegrated) merged_[id] = poses.at(id);
  for (uint32_t id : update.integrated) merged_.emplace(id, poses.at(id));
  return update;
}

void LocalArea::Apply(const std::vector<Op>& ops, LocalAreaUpdate& update) {
  const voxel::Grid& grid = layer_.grid();
  const int32_t vps = grid.voxels_per_side();

  // Which submap blocks reach which local-area block (candidate boxes), in the ops' order.
  struct Contribution {
    size_t op;
    const voxel::TsdfBlock* source;
    const ObservedBits* bits;
    voxel::VoxelIndex first_M, lo, hi;
  };
  std::unordered_map<voxel::BlockIndex, std::vector<Contribution>, voxel::IndexHash> into;
  for (size_t k = 0; k < ops.size(); ++k) {
    const Op& op = ops[k];
    for (const auto& [b_M, bits] : op.submap->observed) {
      const voxel::TsdfBlock* source = op.submap->submap.tsdf.Find(b_M);
      if (source == nullptr) {
        Die("local area: observed block of submap " + std::to_string(op.id) +
            " is missing from its TSDF");
      }
      const auto [lo, hi] = CandidateVoxels(grid, op.T_O_M, b_M);
      const voxel::BlockIndex block_lo = grid.BlockOf(lo);
      const voxel::BlockIndex block_hi = grid.BlockOf(hi);
      for (int32_t bz = block_lo.z(); bz <= block_hi.z(); ++bz) {
        for (int32_t by = block_lo.y(); by <= block_hi.y(); ++by) {
          for (int32_t bx = block_lo.x(); bx <= block_hi.x(); ++bx) {
            into[voxel::BlockIndex(bx, by, bz)].push_back({k, source, &bits, b_M * vps, lo, hi});
          }
        }
      }
    }
  }

  // Every block is allocated here (the threads below only write into their own) and kept
  // allocated while it is emptied and refilled: a block whose voxels are all unobserved holds
  // only zero sums (checked below), exactly what a newly allocated one holds.
  struct Target {
    voxel::BlockIndex index;
    voxel::TsdfBlock* block;
    bool existed;
    bool written = false;
  };
  std::vector<Target> targets;
  targets.reserve(into.size());
  for (const auto& [b_O, contributions] : into) {
    voxel::TsdfBlock* block = layer_.Find(b_O);
    const bool existed = block != nullptr;
    if (!existed) block = &layer_.Allocate(b_O);
    targets.push_back({b_O, block, existed});
  }
  std::sort(targets.begin(), targets.end(),
            [](const Target& a, const Target& b) { return voxel::IndexLess(a.index, b.index); });

  std::vector<OdomToSubmap> to_M;
  to_M.reserve(ops.size());
  for (const Op& op : ops) to_M.emplace_back(op.T_O_M);
  ParallelFor(config_.threads, targets.size(), [&](size_t t) {
    Target& target = targets[t];
    const voxel::VoxelIndex first_O = target.index * vps;
    // Whether the block exists at this point of the sequence: a submap's removal may empty it,
    // a later merge may fill it again.
    bool present = target.existed;
    for (const Contribution& c : into.at(target.index)) {
      const Op& op = ops[c.op];
      const voxel::VoxelIndex from = c.lo.cwiseMax(first_O);
      const voxel::VoxelIndex to = c.hi.cwiseMin(first_O + voxel::VoxelIndex::Constant(vps - 1));
      bool written = false;
      for (int32_t z = from.z(); z <= to.z(); ++z) {
        for (int32_t y = from.y(); y <= to.y(); ++y) {
          for (int32_t x = from.x(); x <= to.x(); ++x) {
            const voxel::VoxelIndex v_O(x, y, z);
            const voxel::VoxelIndex local_M =
                grid.VoxelOf(to_M[c.op](grid.Center(v_O))) - c.first_M;
            if ((local_M.array() < 0).any() || (local_M.array() >= vps).any()) continue;
            const int32_t linear_M = grid.Linear(local_M);
            if (!c.bits->test(linear_M)) continue;
            if (!present && op.sign < 0) {
              Die("local area: removing submap " + std::to_string(op.id) +
                  " from a block the local area does not hold");
            }
            present = true;
            written = true;
            voxel::TsdfVoxel& voxel = target.block->at(grid.Linear(v_O - first_O));
            const bool was_observed = voxel.observed();
            local_map_detail::Accumulate(voxel, c.source->at(linear_M), op.sign);
            if (voxel.observations < 0 ||
                (!voxel.observed() && (voxel.weight != 0 || voxel.weighted_distance != 0))) {
              Die("local area: removing submap " + std::to_string(op.id) +
                  " left a voxel with negative or orphaned sums");
            }
            target.block->used +=
                static_cast<int32_t>(voxel.observed()) - static_cast<int32_t>(was_observed);
          }
        }
      }
      if (written && target.block->used == 0) present = false;
      target.written |= written;
    }
  });

  for (const Target& target : targets) {
    const bool empty = target.block->used == 0;
    if (empty) layer_.Remove(target.index);
    if (!target.written) continue;
    if (!empty) {
      update.changed_blocks.push_back(target.index);
    } else if (target.existed) {
      update.removed_blocks.push_back(target.index);
    }
  }
}

voxel::VoxelState LocalArea::StateAt(const Eigen::Vector3d& p_O) const {
  const voxel::TsdfVoxel* voxel = layer_.FindVoxel(layer_.grid().VoxelOf(p_O));
  return voxel == nullptr ? voxel::VoxelState::kUnknown
                          : voxel::StateOf(*voxel, static_cast<float>(config_.occupied_distance_m));
}

bool LocalArea::Observed(const Eigen::Vector3d& p_O) const {
  const voxel::TsdfVoxel* voxel = layer_.FindVoxel(layer_.grid().VoxelOf(p_O));
  return voxel != nullptr && voxel->observed();
}

}  // namespace glocal::submaps
