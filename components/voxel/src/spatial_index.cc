#include "glocal/voxel/spatial_index.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_set>

#include "glocal/common/result.h"

namespace glocal::voxel {
namespace {

// Block boxes are widened by this much so that rounding in the corner transform can never
// leave out a point that maps into the block (callers map points with their own arithmetic).
constexpr double kBoxPaddingM = 1e-6;

void SortUnique(std::vector<CellIndex>& cells) {
  std::sort(cells.begin(), cells.end(), IndexLess);
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
}

}  // namespace

void SpatialIndexConfig::Validate(ConfigErrors& e) const {
  e.Check(std::isfinite(cell_size_m) && cell_size_m > 0.0, "cell_size_m", cell_size_m,
          "must be finite and > 0");
}

SpatialIndex::SpatialIndex(const SpatialIndexConfig& config) : cell_size_(config.cell_size_m) {
  const ConfigErrors errors = ValidateConfig(config, "spatial_index");
  if (!errors.ok()) Die("invalid SpatialIndexConfig:\n" + errors.ToString());
}

CellIndex SpatialIndex::CellOf(const Eigen::Vector3d& p_O) const {
  const Eigen::Vector3d scaled = (p_O / cell_size_).array().floor();
  constexpr double kMax = std::numeric_limits<int32_t>::max();
  if (!scaled.allFinite() || scaled.cwiseAbs().maxCoeff() >= kMax) {
    Die("SpatialIndex: point (" + std::to_string(p_O.x()) + ", " + std::to_string(p_O.y()) + ", " +
        std::to_string(p_O.z()) + ") is outside the cell index range");
  }
  return scaled.cast<int32_t>();
}

void SpatialIndex::AppendCells(const Eigen::AlignedBox3d& box_O,
                               std::vector<CellIndex>& cells) const {
  if (box_O.isEmpty()) return;
  const CellIndex lo = CellOf(box_O.min());
  const CellIndex hi = CellOf(box_O.max());
  for (int32_t z = lo.z(); z <= hi.z(); ++z) {
    for (int32_t y = lo.y(); y <= hi.y(); ++y) {
      for (int32_t x = lo.x(); x <= hi.x(); ++x) cells.emplace_back(x, y, z);
    }
  }
}

void SpatialIndex::Insert(uint32_t id, const Pose4Dof& T_O_M, const Grid& grid,
                          std::span<const BlockIndex> blocks_M) {
  if (cells_of_.contains(id)) {
    Die("SpatialIndex::Insert: submap " + std::to_string(id) +
        " is already indexed (use Update to move it)");
  }
  const double bs = grid.block_size();
  std::vector<CellIndex> cells;
  for (const BlockIndex& block : blocks_M) {
    const Eigen::Vector3d origin_M = grid.BlockOrigin(block);
    Eigen::AlignedBox3d box_O;
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d offset((corner & 1) ? bs : 0.0, (corner & 2) ? bs : 0.0,
                                   (corner & 4) ? bs : 0.0);
      box_O.extend(T_O_M * (origin_M + offset));
    }
    box_O.min().array() -= kBoxPaddingM;
    box_O.max().array() += kBoxPaddingM;
    AppendCells(box_O, cells);
  }
  SortUnique(cells);
  for (const CellIndex& cell : cells) {
    std::vector<uint32_t>& ids = ids_in_[cell];
    ids.insert(std::lower_bound(ids.begin(), ids.end(), id), id);
  }
  cells_of_.emplace(id, std::move(cells));
}

void SpatialIndex::Update(uint32_t id, const Pose4Dof& T_O_M, const Grid& grid,
                          std::span<const BlockIndex> blocks_M) {
  if (!Remove(id)) Die("SpatialIndex::Update: submap " + std::to_string(id) + " is not indexed");
  Insert(id, T_O_M, grid, blocks_M);
}

bool SpatialIndex::Remove(uint32_t id) {
  auto it = cells_of_.find(id);
  if (it == cells_of_.end()) return false;
  for (const CellIndex& cell : it->second) {
    auto slot = ids_in_.find(cell);
    if (slot == ids_in_.end()) Die("SpatialIndex: cell of submap " + std::to_string(id) + " lost");
    std::vector<uint32_t>& ids = slot->second;
    auto pos = std::lower_bound(ids.begin(), ids.end(), id);
    if (pos == ids.end() || *pos != id) {
      Die("SpatialIndex: submap " + std::to_string(id) + " missing from one of its cells");
    }
    ids.erase(pos);
    if (ids.empty()) ids_in_.erase(slot);
  }
  cells_of_.erase(it);
  return true;
}

std::vector<uint32_t> SpatialIndex::IdsInCells(std::vector<CellIndex> cells) const {
  SortUnique(cells);
  std::vector<uint32_t> out;
  for (const CellIndex& cell : cells) {
    auto it = ids_in_.find(cell);
    if (it != ids_in_.end()) out.insert(out.end(), it->second.begin(), it->second.end());
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::vector<uint32_t> SpatialIndex::SubmapsAt(const Eigen::Vector3d& p_O) const {
  auto it = ids_in_.find(CellOf(p_O));
  return it == ids_in_.end() ? std::vector<uint32_t>{} : it->second;
}

std::vector<uint32_t> SpatialIndex::SubmapsInBox(const Eigen::AlignedBox3d& box_O) const {
  if (box_O.isEmpty()) return {};
  const CellIndex lo = CellOf(box_O.min());
  const CellIndex hi = CellOf(box_O.max());
  const Eigen::Array3d span = (hi - lo).cast<double>().array() + 1.0;
  std::vector<CellIndex> cells;
  if (span.prod() <= static_cast<double>(ids_in_.size())) {
    AppendCells(box_O, cells);
  } else {
    // A box larger than the occupied cells: visit those instead of the box's empty ones.
    for (const auto& [cell, ids] : ids_in_) {
      if ((cell.array() >= lo.array()).all() && (cell.array() <= hi.array()).all()) {
        cells.push_back(cell);
      }
    }
  }
  return IdsInCells(std::move(cells));
}

std::vector<uint32_t> SpatialIndex::SubmapsInBoxes(
    std::span<const Eigen::AlignedBox3d> boxes_O) const {
  std::vector<CellIndex> cells;
  for (const Eigen::AlignedBox3d& box : boxes_O) AppendCells(box, cells);
  return IdsInCells(std::move(cells));
}

std::vector<uint32_t> SpatialIndex::OverlapCandidates(uint32_t id) const {
  std::vector<uint32_t> out = IdsInCells(CellsOf(id));
  out.erase(std::remove(out.begin(), out.end(), id), out.end());
  return out;
}

const std::vector<CellIndex>& SpatialIndex::CellsOf(uint32_t id) const {
  auto it = cells_of_.find(id);
  if (it == cells_of_.end()) Die("SpatialIndex: submap " + std::to_string(id) + " is not indexed");
  return it->second;
}

}  // namespace glocal::voxel
