#pragma once

// One map's stream of block batches over zero-copy data-sharing (producer side of MapMirror):
// updates planned whole and sent a bounded number of batches per step, with a full snapshot
// whenever a reader matched.

#include <algorithm>
#include <deque>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>

#include "glocal/common/result.h"
#include "glocal/common/time.h"
#include "glocal/transport/convert.h"
#include "glocal/transport/publisher.h"
#include "glocal/voxel/wire/block_wire.h"

namespace glocal::voxel::wire {

inline transport::EndpointOptions BatchEndpoint(int32_t max_batches_per_step) {
  transport::EndpointOptions o;
  // A consumer holds a step's batches until its next step: two steps' worth plus a margin, so
  // the pool never reuses a slot a reader may still hold.
  o.depth = 2 * max_batches_per_step + 2;
  return o;
}

// One map's stream of block batches: each update is planned whole (its batches numbered and
// counted), then sent at most max_batches_per_step per step; content is read when a batch is
// sent, and blocks changing meanwhile are sent again in the next update.
template <class PubSubT, class Layer>
class BatchStream {
 public:
  using Batch = typename PubSubT::type;

  BatchStream(std::unique_ptr<transport::Publisher<PubSubT>> publisher, int32_t max_per_step)
      : publisher_(std::move(publisher)), max_per_step_(max_per_step) {}

  bool idle() const { return planned_.empty(); }

  // Plans an update of `changed` and `removed` blocks, or of every block of the layer when a
  // reader matched since the last plan (late joiners and restarted readers).
  void Plan(const Layer& layer, std::vector<voxel::BlockIndex> changed,
            std::vector<voxel::BlockIndex> removed, uint32_t map_id, bool force_snapshot = false) {
    // A data-sharing reader can miss samples written just after the writer saw it match
    // (fastdds_notes.md), so the snapshot after a match is sent again with the next update.
    const uint64_t matched = publisher_->matched_readers_total();
    const bool matched_now = matched != matched_seen_;
    const bool snapshot = force_snapshot || matched_now || repeat_snapshot_;
    repeat_snapshot_ = matched_now;
    matched_seen_ = matched;
    if (snapshot) {
      changed = layer.SortedBlocks();
      removed.clear();
    }
    if (changed.empty() && removed.empty() && !snapshot) return;
    const uint64_t seq = next_seq_++;
    std::vector<Planned> batches;
    for (size_t i = 0; i < changed.size(); i += kBlocksPerBatch) {
      batches.push_back(
          {map_id,
           seq,
           0,
           0,
           snapshot,
           false,
           {changed.begin() + i, changed.begin() + std::min(changed.size(), i + kBlocksPerBatch)}});
    }
    for (size_t i = 0; i < removed.size(); i += kBlocksPerBatch) {
      batches.push_back(
          {map_id,
           seq,
           0,
           0,
           snapshot,
           true,
           {removed.begin() + i, removed.begin() + std::min(removed.size(), i + kBlocksPerBatch)}});
    }
    if (batches.empty()) batches.push_back({map_id, seq, 0, 0, snapshot, false, {}});
    for (size_t i = 0; i < batches.size(); ++i) {
      batches[i].index = static_cast<uint32_t>(i);
      batches[i].count = static_cast<uint32_t>(batches.size());
      planned_.push_back(std::move(batches[i]));
    }
    if (snapshot) ++snapshots_;
  }

  // pose_version goes into TSDF batches (maps merged from submaps; 0 for the others).
  Status Send(const Layer& layer, SimTime stamp, uint8_t frame, uint64_t pose_version = 0) {
    for (int32_t n = 0; n < max_per_step_ && !planned_.empty(); ++n) {
      const Planned p = std::move(planned_.front());
      planned_.pop_front();
      auto loan = publisher_->Borrow();
      if (!loan.ok()) return Error{loan.reason()};
      Batch& b = **loan;
      b.header().stamp(transport::ToWire(stamp));
      b.header().frame(frame);
      b.header().frame_index(p.map_id);
      b.header().seq(sent_);
      b.map_id(p.map_id);
      b.batch_index(p.index);
      b.batch_count(p.count);
      b.update_seq(p.seq);
      b.snapshot(p.snapshot);
      if constexpr (requires { b.pose_version(pose_version); }) b.pose_version(pose_version);
      if (p.remove) {
        FillRemoveBatch(std::span<const voxel::BlockIndex>(p.blocks),
                        static_cast<float>(layer.grid().voxel_size()), b);
      } else {
        FillBatch(layer, p.blocks, b);
      }
      blocks_sent_ += b.num_blocks();
      if (Status s = publisher_->Write(std::move(*loan)); !s.ok()) return s;
      ++sent_;
    }
    return Status::Ok();
  }

  nlohmann::json Summary() const {
    return {{"batches", sent_},
            {"blocks", blocks_sent_},
            {"updates", next_seq_},
            {"snapshots", snapshots_},
            {"pending_batches", planned_.size()}};
  }

 private:
  struct Planned {
    uint32_t map_id;
    uint64_t seq;
    uint32_t index;
    uint32_t count;
    bool snapshot;
    bool remove;
    std::vector<voxel::BlockIndex> blocks;
  };
  std::unique_ptr<transport::Publisher<PubSubT>> publisher_;
  int32_t max_per_step_;
  std::deque<Planned> planned_;
  uint64_t matched_seen_ = 0;
  bool repeat_snapshot_ = false;
  uint64_t next_seq_ = 0;
  uint64_t sent_ = 0;
  uint64_t blocks_sent_ = 0;
  uint64_t snapshots_ = 0;
};

}  // namespace glocal::voxel::wire
