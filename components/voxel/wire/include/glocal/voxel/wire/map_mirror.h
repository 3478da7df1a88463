#pragma once

// A consumer's copy of a published voxel map (the sliding window's TSDF + ESDF), kept from the
// block-batch stream: updates replace or drop blocks, a snapshot update replaces everything. The
// mirror knows whether it is synchronized: it is after a complete snapshot, and stays so while
// every update arrives whole and in order; a gap (a lost or skipped batch) clears it until the
// next snapshot (which the producer sends whenever a reader matches).

#include <cstdint>
#include <unordered_set>

#include "glocal/common/result.h"
#include "glocal/voxel/wire/block_wire.h"

namespace glocal::voxel::wire {

struct MirrorStats {
  uint64_t batches = 0;
  uint64_t invalid = 0;    // rejected by ValidateBatch, dropped
  uint64_t gaps = 0;       // updates found incomplete or out of order while synchronized
  uint64_t snapshots = 0;  // complete snapshots applied
};

class MapMirror {
 public:
  MapMirror(const voxel::LayerConfig& layer, uint32_t map_id);

  // Applies a batch of this mirror's map (other map ids are ignored); an invalid batch is
  // dropped, counted, and its reason returned.
  Status Apply(const TsdfBatch& batch);
  Status Apply(const EsdfBatch& batch);

  const TsdfWireLayer& tsdf() const { return tsdf_.layer; }
  const voxel::EsdfLayer& esdf() const { return esdf_.layer; }
  bool synchronized() const { return tsdf_.synchronized && esdf_.synchronized; }
  MirrorStats tsdf_stats() const { return tsdf_.stats; }
  MirrorStats esdf_stats() const { return esdf_.stats; }

 private:
  template <class Layer>
  struct Track {
    explicit Track(const voxel::LayerConfig& config) : layer(config) {}
    Layer layer;
    uint64_t update_seq = 0;
    uint32_t next_index = 0;  // expected batch_index; 0 between updates
    bool in_snapshot = false;
    bool synchronized = false;
    std::unordered_set<voxel::BlockIndex, voxel::IndexHash> snapshot_blocks;
    MirrorStats stats;
  };
  template <class Batch, class Layer>
  Status ApplyTo(const Batch& batch, Track<Layer>& track);

  uint32_t map_id_;
  float voxel_size_m_;
  Track<TsdfWireLayer> tsdf_;
  Track<voxel::EsdfLayer> esdf_;
};

}  // namespace glocal::voxel::wire
