#pragma once

// Finished submaps from the sliding window's two streams: the Submap message (id, time span,
// poses) and its blocks, one complete TsdfBlockBatch update with map_id == submap id. A submap
// is complete when both have arrived and every batch of the update came in order; it is then
// handed out with its voxels back as integer sums (ToTsdfLayer).

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <vector>

#include <nlohmann/json.hpp>

#include "glocal/common/result.h"
#include "glocal/voxel/submap.h"
#include "glocal/voxel/wire/block_wire.h"
#include "glocal_msgs/mapping.h"

namespace glocal::voxel::wire {

struct AssemblerStats {
  uint64_t headers = 0;
  uint64_t batches = 0;
  uint64_t invalid = 0;     // a header or batch that failed validation, dropped
  uint64_t duplicates = 0;  // ids already completed
  uint64_t restarts = 0;    // an update broken off (gap or new update): its blocks dropped
  uint64_t completed = 0;
  nlohmann::json ToJson() const;
};

class SubmapAssembler {
 public:
  explicit SubmapAssembler(const voxel::LayerConfig& layer);

  // Invalid input is dropped, counted, and its reason returned.
  Status AddHeader(const glocal_msgs::mapping::Submap& m);
  Status AddBatch(const TsdfBatch& batch);
  // Ids at or below this one are treated as duplicates (a restarted process resumes after the
  // submaps it has persisted).
  void SetCompletedThrough(uint32_t id);

  // The submaps completed since the last call, in id order.
  std::vector<voxel::Submap> TakeComplete();
  // Submaps with a header or blocks still missing.
  size_t pending() const { return pending_.size(); }
  const AssemblerStats& stats() const { return stats_; }

 private:
  struct Pending {
    explicit Pending(const voxel::LayerConfig& layer) : blocks(layer) {}
    std::optional<voxel::Submap> header;  // everything but the TSDF
    uint32_t expected_blocks = 0;
    TsdfWireLayer blocks;
    uint64_t update_seq = 0;
    uint32_t next_index = 0;
    bool blocks_complete = false;
  };
  Pending& Slot(uint32_t id);
  bool Done(uint32_t id) const;
  void MoveIfComplete(uint32_t id);

  voxel::LayerConfig layer_;
  std::map<uint32_t, Pending> pending_;
  std::vector<voxel::Submap> complete_;
  std::optional<uint32_t> completed_through_;
  std::set<uint32_t> completed_;
  AssemblerStats stats_;
};

}  // namespace glocal::voxel::wire
