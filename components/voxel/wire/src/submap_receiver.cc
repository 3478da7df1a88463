#include "glocal/voxel/wire/submap_receiver.h"

#include <spdlog/spdlog.h>

#include "glocal/transport/topics.h"

namespace glocal::voxel::wire {

Result<std::unique_ptr<SubmapReceiver>> SubmapReceiver::Create(transport::Participant& participant,
                                                               const voxel::LayerConfig& layer,
                                                               std::string component) {
  transport::SubscriberOptions<HeaderType> header_options;
  header_options.queue_capacity = 8;
  auto headers =
      transport::Subscriber<HeaderType>::Create(participant, topics::kSubmap, header_options);
  if (!headers.ok()) return Error{headers.reason()};
  // The window publishes up to max_batches_per_step (4 by default) batches a step.
  auto blocks = SubscribeBatchCopies(participant, topics::kSubmapBlocks);
  if (!blocks.ok()) return Error{blocks.reason()};
  return std::unique_ptr<SubmapReceiver>(new SubmapReceiver(
      std::move(headers).value(), std::move(blocks).value(), layer, std::move(component)));
}

std::vector<voxel::Submap> SubmapReceiver::Take(SimTime time) {
  for (const auto& h : headers_->TakeBefore(time)) {
    if (Status s = assembler_.AddHeader(*h); !s.ok())
      spdlog::warn("{}: {}", component_, s.reason());
  }
  for (const auto& b : blocks_->TakeBefore(time)) {
    if (!b.valid()) {
      ++overwritten_;
      continue;
    }
    if (Status s = assembler_.AddBatch(*b); !s.ok()) spdlog::warn("{}: {}", component_, s.reason());
  }
  return assembler_.TakeComplete();
}

}  // namespace glocal::voxel::wire
