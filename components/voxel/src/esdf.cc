#include "glocal/voxel/esdf.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <numeric>
#include <string>
#include <unordered_map>

#include "glocal/common/parallel.h"

namespace glocal::voxel {

namespace {

// Squared voxel distances stay far below int32 overflow with this cap (checked per update).
constexpr double kMaxFarSquared = static_cast<double>(1 << 28);
// Dense boxes above this many cells would not fit the int32 envelope arithmetic's assumptions
// nor any sane memory budget; a window never comes near it.
constexpr size_t kMaxBoxCells = size_t{1} << 31;

int32_t ChebyshevDistance(const BlockIndex& a, const BlockIndex& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

int32_t FindRoot(std::vector<int32_t>& parent, int32_t i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

void Unite(std::vector<int32_t>& parent, int32_t a, int32_t b) {
  a = FindRoot(parent, a);
  b = FindRoot(parent, b);
  // The smaller index wins so the roots do not depend on the order of the unions.
  if (a != b) parent[std::max(a, b)] = std::min(a, b);
}

// 1-D lower envelope of parabolas over f[0..n) (values >= far are not sites), written to out
// with stride; values are capped at far. v and h hold n entries of scratch.
void Envelope(const int32_t* f, int32_t n, int32_t far32, int32_t* out, size_t stride, int32_t* v,
              int64_t* h) {
  // Lower envelope of the parabolas h_q - 2 q x + x^2 (h_q = f_q + q^2) of the sites q. The
  // intersection of consecutive envelope parabolas a < b lies at (h_b - h_a) / (2 (b - a)); all
  // comparisons of intersections are cross-multiplied, so they are exact integer arithmetic and
  // need no division.
  int32_t k = -1;
  for (int32_t q = 0; q < n; ++q) {
    if (f[q] >= far32) continue;  // capped values can never be the clamped minimum
    const int64_t hq = f[q] + static_cast<int64_t>(q) * q;
    // Pops v[k] while the new parabola undercuts it before v[k] undercuts v[k - 1].
    while (k > 0 && (hq - h[k]) * (v[k] - v[k - 1]) <= (h[k] - h[k - 1]) * (q - v[k])) --k;
    ++k;
    v[k] = q;
    h[k] = hq;
  }
  if (k < 0) return;
  int32_t j = 0;
  const int64_t far = far32;
  for (int32_t x = 0; x < n; ++x) {
    while (j < k && h[j + 1] - h[j] < 2 * static_cast<int64_t>(x) * (v[j + 1] - v[j])) ++j;
    const int64_t d = x - v[j];
    out[stride * x] =
        static_cast<int32_t>(std::min(h[j] - static_cast<int64_t>(v[j]) * v[j] + d * d, far));
  }
}

}  // namespace

void EsdfConfig::Validate(ConfigErrors& e) const {
  e.Check(std::isfinite(max_distance_m) && max_distance_m >= 2.5 && max_distance_m <= 100.0,
          "max_distance_m", max_distance_m, "must be in [2.5, 100]");
  e.Check(std::isfinite(occupied_distance_m) && occupied_distance_m < max_distance_m,
          "occupied_distance_m", occupied_distance_m, "must be finite and < max_distance_m");
  e.Check(threads >= 1 && threads <= 64, "threads", threads, "must be in [1, 64]");
}

EsdfIntegrator::EsdfIntegrator(const EsdfConfig& config) : config_(config) {
  const ConfigErrors errors = ValidateConfig(config_, "esdf");
  if (!errors.ok()) Die("invalid EsdfConfig:\n" + errors.ToString());
}

EsdfUpdate EsdfIntegrator::Update(const TsdfLayer& tsdf, EsdfLayer& esdf) const {
  const Grid& grid = tsdf.grid();
  if (grid.voxel_size() != esdf.grid().voxel_size() ||
      grid.voxels_per_side() != esdf.grid().voxels_per_side()) {
    Die("EsdfIntegrator: TSDF and ESDF layers have different grids");
  }
  const double max_voxels = config_.max_distance_m * grid.inv_voxel_size();
  if (max_voxels * max_voxels >= kMaxFarSquared) {
    Die("EsdfIntegrator: max_distance_m / voxel_size_m is too large for integer squared distances");
  }
  // Integer squared distances of far_ or more are beyond the max distance (strictly).
  far_ = static_cast<int32_t>(std::floor(max_voxels * max_voxels)) + 1;
  distance_of_squared_.resize(static_cast<size_t>(far_) + 1);
  const float max_distance = static_cast<float>(config_.max_distance_m);
  for (int32_t r = 0; r <= far_; ++r) {
    const double d = std::sqrt(static_cast<double>(r)) * grid.voxel_size();
    distance_of_squared_[r] =
        r == far_ ? max_distance : std::min(static_cast<float>(d), max_distance);
  }

  EsdfUpdate update;
  for (const BlockIndex& b : esdf.SortedBlocks()) {
    if (tsdf.Find(b) == nullptr) {
      esdf.Remove(b);
      update.removed.push_back(b);
    }
  }
  const std::vector<BlockIndex> blocks = tsdf.SortedBlocks();
  std::vector<const TsdfBlock*> cluster_blocks;
  for (const std::vector<size_t>& cluster : Clusters(blocks, grid)) {
    cluster_blocks.clear();
    for (size_t i : cluster) cluster_blocks.push_back(tsdf.Find(blocks[i]));
    UpdateCluster(tsdf, cluster_blocks, esdf, update.changed);
  }
  std::sort(update.changed.begin(), update.changed.end(), IndexLess);
  update.voxels = static_cast<uint64_t>(blocks.size()) * grid.voxels_per_block();
  return update;
}

std::vector<std::vector<size_t>> EsdfIntegrator::Clusters(const std::vector<BlockIndex>& blocks,
                                                          const Grid& grid) const {
  // Blocks with a Chebyshev gap g > reach have voxel centres at least (g - 1) * vps + 1 voxels
  // apart, more than the max distance: they cannot change each other's clamped distances, and
  // for the conservative field the unknown space between them is an obstacle either way.
  const double max_voxels = config_.max_distance_m * grid.inv_voxel_size();
  const int32_t reach = static_cast<int32_t>(std::floor(max_voxels / grid.voxels_per_side())) + 1;
  const size_t n = blocks.size();
  std::vector<int32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0);

  const double neighbourhood = std::pow(2.0 * reach + 1.0, 3.0);
  if (neighbourhood <= static_cast<double>(n)) {
    std::unordered_map<BlockIndex, int32_t, IndexHash> index_of;
    index_of.reserve(n);
    for (size_t i = 0; i < n; ++i) index_of.emplace(blocks[i], static_cast<int32_t>(i));
    for (size_t i = 0; i < n; ++i) {
      for (int32_t dz = -reach; dz <= reach; ++dz) {
        for (int32_t dy = -reach; dy <= reach; ++dy) {
          for (int32_t dx = -reach; dx <= reach; ++dx) {
            const auto it = index_of.find(blocks[i] + BlockIndex(dx, dy, dz));
            if (it != index_of.end()) Unite(parent, static_cast<int32_t>(i), it->second);
          }
        }
      }
    }
  } else {
    for (size_t i = 0; i < n; ++i) {
      for (size_t j = i + 1; j < n; ++j) {
        if (ChebyshevDistance(blocks[i], blocks[j]) <= reach) {
          Unite(parent, static_cast<int32_t>(i), static_cast<int32_t>(j));
        }
      }
    }
  }

  std::vector<std::vector<size_t>> clusters;
  std::vector<int32_t> cluster_of_root(n, -1);
  for (size_t i = 0; i < n; ++i) {
    const int32_t root = FindRoot(parent, static_cast<int32_t>(i));
    if (cluster_of_root[root] < 0) {
      cluster_of_root[root] = static_cast<int32_t>(clusters.size());
      clusters.emplace_back();
    }
    clusters[cluster_of_root[root]].push_back(i);
  }
  return clusters;
}

void EsdfIntegrator::UpdateCluster(const TsdfLayer& tsdf,
                                   const std::vector<const TsdfBlock*>& blocks, EsdfLayer& esdf,
                                   std::vector<BlockIndex>& changed) const {
  const Grid& grid = tsdf.grid();
  const int32_t vps = grid.voxels_per_side();
  BlockIndex lo = blocks.front()->index();
  BlockIndex hi = lo;
  for (const TsdfBlock* b : blocks) {
    lo = lo.cwiseMin(b->index());
    hi = hi.cwiseMax(b->index());
  }
  // One voxel of padding suffices for the conservative field (all unknown): for a voxel p in the
  // box, any obstacle q outside the padded box has a nearer one, q clamped into the padding,
  // which lies outside every block. The optimistic field has no sites outside blocks at all.
  const int32_t pad = config_.conservative ? 1 : 0;
  Box box;
  box.min_voxel = lo * vps - Eigen::Vector3i::Constant(pad);
  const Eigen::Array3d extent =
      ((hi - lo).cast<double>().array() + 1.0) * vps + 2.0 * pad;  // no int32 overflow here
  if (extent.prod() > static_cast<double>(kMaxBoxCells)) {
    Die("EsdfIntegrator: a cluster of blocks spans a dense box of more than 2^31 voxels");
  }
  box.size = extent.cast<int32_t>().matrix();
  const size_t cells = box.cells();
  const size_t nx = box.size.x();
  const size_t nxy = nx * box.size.y();

  optimistic_.assign(cells, far_);
  if (config_.conservative) conservative_.assign(cells, 0);
  const float occupied = static_cast<float>(config_.occupied_distance_m);
  const size_t voxels_per_block = grid.voxels_per_block();
  states_.resize(blocks.size() * voxels_per_block);
  ParallelFor(config_.threads, blocks.size(), [&](size_t bi) {
    const TsdfBlock* block = blocks[bi];
    VoxelState* states = &states_[bi * voxels_per_block];
    const Eigen::Vector3i o = block->index() * vps - box.min_voxel;
    int32_t linear = 0;
    for (int32_t z = 0; z < vps; ++z) {
      for (int32_t y = 0; y < vps; ++y) {
        const size_t row = o.x() + nx * (o.y() + y) + nxy * (o.z() + z);
        for (int32_t x = 0; x < vps; ++x, ++linear) {
          const VoxelState state = StateOf(block->at(linear), occupied);
          states[linear] = state;
          optimistic_[row + x] = state == VoxelState::kOccupied ? 0 : far_;
          if (config_.conservative) conservative_[row + x] = state == VoxelState::kFree ? far_ : 0;
        }
      }
    }
  });

  SquaredDistanceTransform(box, optimistic_);
  if (config_.conservative) SquaredDistanceTransform(box, conservative_);

  // Blocks are allocated here, so that the threads below only write into their own block.
  std::vector<EsdfBlock*> outs(blocks.size());
  std::vector<uint8_t> differs(blocks.size());
  for (size_t bi = 0; bi < blocks.size(); ++bi) {
    outs[bi] = esdf.Find(blocks[bi]->index());
    differs[bi] = outs[bi] == nullptr;
    if (outs[bi] == nullptr) outs[bi] = &esdf.Allocate(blocks[bi]->index());
  }
  ParallelFor(config_.threads, blocks.size(), [&](size_t bi) {
    const VoxelState* states = &states_[bi * voxels_per_block];
    EsdfBlock* out = outs[bi];
    const Eigen::Vector3i o = blocks[bi]->index() * vps - box.min_voxel;
    int32_t used = 0;
    int32_t linear = 0;
    for (int32_t z = 0; z < vps; ++z) {
      for (int32_t y = 0; y < vps; ++y) {
        const size_t row = o.x() + nx * (o.y() + y) + nxy * (o.z() + z);
        for (int32_t x = 0; x < vps; ++x, ++linear) {
          EsdfVoxel v;
          v.state = states[linear];
          v.distance_m = distance_of_squared_[optimistic_[row + x]];
          if (config_.conservative) {
            v.conservative_distance_m = distance_of_squared_[conservative_[row + x]];
          }
          used += v.state != VoxelState::kUnknown;
          EsdfVoxel& slot = out->at(linear);
          if (!(slot == v)) {
            slot = v;
            differs[bi] = 1;
          }
        }
      }
    }
    out->used = used;
  });
  for (size_t bi = 0; bi < blocks.size(); ++bi) {
    if (differs[bi]) changed.push_back(blocks[bi]->index());
  }
}

void EsdfIntegrator::SquaredDistanceTransform(const Box& box, std::vector<int32_t>& cells) const {
  const int32_t nx = box.size.x();
  const int32_t ny = box.size.y();
  const int32_t nz = box.size.z();
  const size_t sx = nx;
  const size_t sxy = sx * ny;
  const int32_t pad = config_.conservative ? 1 : 0;
  const int64_t far = far_;

  // Along x the sites are binary, so the nearest one per row is two scans, no parabolas.
  ParallelFor(config_.threads, nz, [&](size_t z) {
    for (int32_t y = 0; y < ny; ++y) {
      int32_t* row = &cells[sx * y + sxy * z];
      int64_t last = -1;
      for (int32_t x = 0; x < nx; ++x) {
        if (row[x] == 0) {
          last = x;
        } else if (last >= 0) {
          const int64_t d = x - last;
          row[x] = static_cast<int32_t>(std::min(d * d, far));
        }
      }
      if (last < 0) continue;  // no site in this row: all stay far
      int64_t next = -1;
      for (int32_t x = nx - 1; x >= 0; --x) {
        if (row[x] == 0) {
          next = x;
        } else if (next >= 0) {
          const int64_t d = next - x;
          row[x] = static_cast<int32_t>(std::min<int64_t>(row[x], std::min(d * d, far)));
        }
      }
    }
  });

  // Only cells inside the padding's inner box are read out, so later passes skip the padding.
  ParallelFor(config_.threads, nz,
              [&](size_t z) { EnvelopePass(&cells[pad + sxy * z], nx - 2 * pad, 1, ny, sx); });
  ParallelFor(config_.threads, ny - 2 * pad, [&](size_t i) {
    EnvelopePass(&cells[pad + sx * (pad + i)], nx - 2 * pad, 1, nz, sxy);
  });
}

void EsdfIntegrator::EnvelopePass(int32_t* first, int32_t lines, size_t line_step, int32_t count,
                                  size_t stride) const {
  std::vector<int32_t> line(count), sites(count);
  std::vector<int64_t> heights(count);
  for (int32_t k = 0; k < lines; ++k) {
    int32_t* column = first + line_step * k;
    bool any = false;
    for (int32_t c = 0; c < count; ++c) {
      line[c] = column[stride * c];
      any |= line[c] < far_;
    }
    if (any) Envelope(line.data(), count, far_, column, stride, sites.data(), heights.data());
  }
}

}  // namespace glocal::voxel
