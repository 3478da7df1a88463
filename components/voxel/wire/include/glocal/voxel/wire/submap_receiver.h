#pragma once

// The window's finished submaps as a consumer process receives them: the Submap messages and
// their block batches, assembled (SubmapAssembler). Every consumer of submaps (the global map,
// the frontier service) reads them through this.
//
// The block batches are read as copies (profile glocal_stream_copy), not in the writer's
// data-sharing pool: a Fast DDS 2.9 data-sharing reader that attaches to a running writer's pool
// can wedge (it never acknowledges again, the writer's pool stays full and the sliding window
// stops; eProsima/Fast-DDS#6490, #6338), and consumers are the processes that get restarted.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "glocal/common/result.h"
#include "glocal/common/time.h"
#include "glocal/transport/participant.h"
#include "glocal/transport/subscriber.h"
#include "glocal/voxel/submap.h"
#include "glocal/voxel/wire/submap_assembler.h"
#include "glocal_msgs/mappingPubSubTypes.h"

namespace glocal::voxel::wire {

// A reader of a block-batch topic (the window's TSDF or ESDF, the submap blocks, the local
// area) that takes copies rather than reading the writer's pool in place (see above), with room
// for 8 batches.
template <class PubSubT = glocal_msgs::mapping::TsdfBlockBatchPubSubType>
Result<std::unique_ptr<transport::LoanSubscriber<PubSubT>>> SubscribeBatchCopies(
    transport::Participant& participant, const char* topic) {
  transport::EndpointOptions options;
  options.profile = "glocal_stream_copy";
  return transport::LoanSubscriber<PubSubT>::Create(participant, topic, options, 8);
}

class SubmapReceiver {
 public:
  // `component` prefixes the warnings about dropped input.
  static Result<std::unique_ptr<SubmapReceiver>> Create(transport::Participant& participant,
                                                        const voxel::LayerConfig& layer,
                                                        std::string component);

  // The submaps completed by what arrived before `time`, in id order.
  std::vector<voxel::Submap> Take(SimTime time);
  // See SubmapAssembler::SetCompletedThrough.
  void SetCompletedThrough(uint32_t id) { assembler_.SetCompletedThrough(id); }

  const AssemblerStats& stats() const { return assembler_.stats(); }
  // Batches overwritten in the reader's queue before they were read (dropped).
  uint64_t overwritten() const { return overwritten_; }

 private:
  using HeaderType = glocal_msgs::mapping::SubmapPubSubType;
  using TsdfType = glocal_msgs::mapping::TsdfBlockBatchPubSubType;
  SubmapReceiver(std::unique_ptr<transport::Subscriber<HeaderType>> headers,
                 std::unique_ptr<transport::LoanSubscriber<TsdfType>> blocks,
                 const voxel::LayerConfig& layer, std::string component)
      : headers_(std::move(headers)),
        blocks_(std::move(blocks)),
        assembler_(layer),
        component_(std::move(component)) {}

  std::unique_ptr<transport::Subscriber<HeaderType>> headers_;
  std::unique_ptr<transport::LoanSubscriber<TsdfType>> blocks_;
  SubmapAssembler assembler_;
  std::string component_;
  uint64_t overwritten_ = 0;
};

}  // namespace glocal::voxel::wire
