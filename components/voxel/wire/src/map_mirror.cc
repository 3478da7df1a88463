#include "glocal/voxel/wire/map_mirror.h"

#include <vector>

namespace glocal::voxel::wire {

MapMirror::MapMirror(const voxel::LayerConfig& layer, uint32_t map_id)
    : map_id_(map_id),
      voxel_size_m_(static_cast<float>(layer.voxel_size_m)),
      tsdf_(layer),
      esdf_(layer) {}

Status MapMirror::Apply(const TsdfBatch& batch) { return ApplyTo(batch, tsdf_); }
Status MapMirror::Apply(const EsdfBatch& batch) { return ApplyTo(batch, esdf_); }

template <class Batch, class Layer>
Status MapMirror::ApplyTo(const Batch& batch, Track<Layer>& track) {
  if (batch.map_id() != map_id_) return Status::Ok();
  if (Status s = ValidateBatch(batch, voxel_size_m_); !s.ok()) {
    ++track.stats.invalid;
    return s;
  }
  ++track.stats.batches;
  const bool starts = batch.batch_index() == 0;
  const bool in_order =
      starts ? track.next_index == 0
             : batch.update_seq() == track.update_seq && batch.batch_index() == track.next_index;
  if (!in_order) {
    // Before its first snapshot a mirror joins mid-stream: only a gap after it means loss.
    if (track.synchronized) ++track.stats.gaps;
    track.synchronized = false;
    track.in_snapshot = false;  // an incomplete snapshot cannot say which blocks to drop
  }
  if (starts) {
    track.in_snapshot = batch.snapshot();
    track.snapshot_blocks.clear();
  }
  track.update_seq = batch.update_seq();
  ApplyBatch(batch, track.layer);
  if (track.in_snapshot) {
    for (uint32_t i = 0; i < batch.num_blocks(); ++i) {
      track.snapshot_blocks.insert({batch.block_x()[i], batch.block_y()[i], batch.block_z()[i]});
    }
  }
  const bool ends = batch.batch_index() + 1 == batch.batch_count();
  track.next_index = ends ? 0 : batch.batch_index() + 1;
  if (ends && track.in_snapshot) {
    std::vector<voxel::BlockIndex> stale;
    track.layer.ForEachBlock([&](const auto& block) {
      if (!track.snapshot_blocks.contains(block.index())) stale.push_back(block.index());
    });
    for (const voxel::BlockIndex& b : stale) track.layer.Remove(b);
    track.in_snapshot = false;
    track.synchronized = true;
    ++track.stats.snapshots;
  }
  return Status::Ok();
}

}  // namespace glocal::voxel::wire
