#pragma once

// Voxel blocks on the wire (glocal_msgs/mapping.idl): layers to block batches and back.
// TSDF voxels travel as their derived (distance, weight) floats; ESDF voxels exactly.

#include <span>
#include <string>

#include "glocal/common/result.h"
#include "glocal/voxel/voxels.h"
#include "glocal_msgs/mapping.h"

namespace glocal::voxel::wire {

using TsdfBatch = glocal_msgs::mapping::TsdfBlockBatch;
using EsdfBatch = glocal_msgs::mapping::EsdfBlockBatch;

inline constexpr size_t kBlocksPerBatch = glocal_msgs::mapping::kMaxBlocksPerBatch;

// A TSDF voxel as it travels: the derived distance and weight (weight 0: never observed).
struct TsdfWireVoxel {
  float distance_m = 0.0f;
  float weight = 0.0f;
  bool observed() const { return weight > 0.0f; }
  bool operator==(const TsdfWireVoxel&) const = default;
};
using TsdfWireLayer = voxel::Layer<TsdfWireVoxel>;

// Back to integer sums, deterministically: the weight is a multiple of 1/kWeightScale (exact in
// a float below 2^14), the weighted distance is re-quantized from the float distance. A layer
// round-tripped through the wire is not bit-identical to its producer's (the observation count
// becomes 0 or 1), but the same wire content always gives the same voxels.
voxel::TsdfVoxel ToTsdfVoxel(const TsdfWireVoxel& v);
voxel::TsdfLayer ToTsdfLayer(const TsdfWireLayer& layer);

// Blocks that do not exist in the layer are skipped. `blocks` holds at most kBlocksPerBatch.
void FillBatch(const voxel::TsdfLayer& layer, std::span<const voxel::BlockIndex> blocks,
               TsdfBatch& batch);
void FillBatch(const voxel::EsdfLayer& layer, std::span<const voxel::BlockIndex> blocks,
               EsdfBatch& batch);
// A BATCH_REMOVE batch of the given block indices.
template <class Batch>
void FillRemoveBatch(std::span<const voxel::BlockIndex> blocks, float voxel_size_m, Batch& batch) {
  batch.kind(glocal_msgs::mapping::BATCH_REMOVE);
  batch.voxel_size_m(voxel_size_m);
  batch.num_blocks(static_cast<uint32_t>(blocks.size()));
  for (size_t i = 0; i < blocks.size(); ++i) {
    batch.block_x()[i] = blocks[i].x();
    batch.block_y()[i] = blocks[i].y();
    batch.block_z()[i] = blocks[i].z();
  }
}

// Rejects what a reader cannot apply: counts beyond capacity, an unknown kind, a batch index
// outside its update, a voxel size other than the reader's, non-finite voxel values, unknown
// voxel states. The reason names the field.
Status ValidateBatch(const TsdfBatch& batch, float voxel_size_m);
Status ValidateBatch(const EsdfBatch& batch, float voxel_size_m);

// Writes the batch's blocks into the layer (BATCH_UPDATE: replace; BATCH_REMOVE: drop). The
// batch must be valid (ValidateBatch).
void ApplyBatch(const TsdfBatch& batch, TsdfWireLayer& layer);
void ApplyBatch(const EsdfBatch& batch, voxel::EsdfLayer& layer);

// FNV-1a over every block in IndexLess order: its index and its voxels as they travel. A
// producer's layer and a consumer's mirror of it hash equal iff their wire content is equal.
uint64_t WireHash(const voxel::TsdfLayer& layer);
uint64_t WireHash(const TsdfWireLayer& layer);
uint64_t WireHash(const voxel::EsdfLayer& layer);

}  // namespace glocal::voxel::wire
