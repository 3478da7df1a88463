#include "glocal/relay/node/relay_nodes.h"

#include <cinttypes>
#include <cstdio>
#include <span>

#include <spdlog/spdlog.h>

#include "glocal/transport/convert.h"
#include "glocal/transport/publisher.h"
#include "glocal/transport/subscriber.h"
#include "glocal_msgs/mappingPubSubTypes.h"

namespace glocal::relay {

namespace {

using BatchType = glocal_msgs::mapping::TsdfBlockBatchPubSubType;
using Batch = glocal_msgs::mapping::TsdfBlockBatch;

transport::EndpointOptions BatchEndpoint() {
  transport::EndpointOptions o;
  o.profile = "glocal_stream";
  // 4 MiB samples: a small pool, but larger than the reader queue (4) so no slot is reused
  // while a reader still holds it.
  o.depth = 8;
  return o;
}

// Malformed batches are dropped and counted, never passed on.
class BatchCheck {
 public:
  bool Accept(const Batch& b) {
    if (b.num_blocks() <= kMaxBlocksPerBatch) return true;
    ++invalid_;
    spdlog::warn("dropped a batch with num_blocks {} > {}; {} dropped so far", b.num_blocks(),
                 kMaxBlocksPerBatch, invalid_);
    return false;
  }
  uint64_t invalid() const { return invalid_; }

 private:
  uint64_t invalid_ = 0;
};

void StampBatch(Batch& b, const transport::Tick& tick, uint64_t seq) {
  b.header().stamp(transport::ToWire(tick.time));
  b.header().frame(glocal_msgs::common::FRAME_ODOMETRY);
  b.header().frame_index(0);
  b.header().seq(seq);
}

std::string Hex(uint64_t v) {
  char buffer[17];
  std::snprintf(buffer, sizeof(buffer), "%016" PRIx64, v);
  return buffer;
}

class SourceNode final : public transport::Node {
 public:
  SourceNode(const SourceConfig& config, uint64_t seed,
             std::unique_ptr<transport::Publisher<BatchType>> out)
      : config_(config), seed_(seed), out_(std::move(out)) {}

  Status Step(const transport::Tick& tick) override {
    auto loan = out_->Borrow();
    if (!loan.ok()) return Error{loan.reason()};
    Batch& b = **loan;
    StampBatch(b, tick, tick.step);
    b.map_id(0);
    b.batch_index(0);
    b.batch_count(1);
    b.kind(glocal_msgs::mapping::BATCH_UPDATE);
    b.voxel_size_m(0.2f);
    b.num_blocks(config_.blocks_per_step);
    const size_t voxels = size_t{config_.blocks_per_step} * kVoxelsPerBlock;
    for (uint32_t i = 0; i < config_.blocks_per_step; ++i) {
      b.block_x()[i] = static_cast<int32_t>(i);
      b.block_y()[i] = static_cast<int32_t>(tick.step % 1000);
      b.block_z()[i] = 0;
    }
    FillPayload(seed_, tick.step, std::span(b.distance().data(), voxels),
                std::span(b.weight().data(), voxels));
    ++sent_;
    return out_->Write(std::move(*loan));
  }

  nlohmann::json Summary() const override { return {{"batches_sent", sent_}}; }

 private:
  SourceConfig config_;
  uint64_t seed_;
  std::unique_ptr<transport::Publisher<BatchType>> out_;
  uint64_t sent_ = 0;
};

class StageNode final : public transport::Node, private BatchCheck {
 public:
  StageNode(const StageConfig& config, std::unique_ptr<transport::LoanSubscriber<BatchType>> in,
            std::unique_ptr<transport::Publisher<BatchType>> out)
      : smoother_(config.gain), in_(std::move(in)), out_(std::move(out)) {}

  Status Step(const transport::Tick& tick) override {
    for (auto& sample : in_->TakeBefore(tick.time)) {
      if (!Accept(*sample)) continue;
      auto loan = out_->Borrow();
      if (!loan.ok()) return Error{loan.reason()};
      Batch& b = **loan;
      const size_t voxels = size_t{sample->num_blocks()} * kVoxelsPerBlock;
      StampBatch(b, tick, forwarded_);
      b.map_id(sample->map_id());
      b.batch_index(sample->batch_index());
      b.batch_count(sample->batch_count());
      b.kind(sample->kind());
      b.voxel_size_m(sample->voxel_size_m());
      b.num_blocks(sample->num_blocks());
      b.block_x() = sample->block_x();
      b.block_y() = sample->block_y();
      b.block_z() = sample->block_z();
      std::copy_n(sample->distance().begin(), voxels, b.distance().begin());
      std::copy_n(sample->weight().begin(), voxels, b.weight().begin());
      if (!sample.valid()) return Error{"input batch overwritten while being read"};
      smoother_.Apply(std::span(b.distance().data(), voxels));
      ++forwarded_;
      if (Status s = out_->Write(std::move(*loan)); !s.ok()) return s;
    }
    return Status::Ok();
  }

  nlohmann::json Summary() const override {
    const auto stats = in_->stats();
    return {{"batches_forwarded", forwarded_}, {"received", stats.received},
            {"dropped_overflow", stats.dropped_overflow}, {"dropped_invalid", invalid()},
            {"lost", stats.lost}};
  }

 private:
  Smoother smoother_;
  std::unique_ptr<transport::LoanSubscriber<BatchType>> in_;
  std::unique_ptr<transport::Publisher<BatchType>> out_;
  uint64_t forwarded_ = 0;
};

class SinkNode final : public transport::Node, private BatchCheck {
 public:
  explicit SinkNode(std::unique_ptr<transport::LoanSubscriber<BatchType>> in) : in_(std::move(in)) {}

  Status Step(const transport::Tick& tick) override {
    for (auto& sample : in_->TakeBefore(tick.time)) {
      if (!Accept(*sample)) continue;
      const size_t voxels = size_t{sample->num_blocks()} * kVoxelsPerBlock;
      hash_.AddValue(tick.step);
      hash_.AddValue(sample->header().stamp().nanoseconds());
      hash_.AddValue(sample->num_blocks());
      hash_.Add(sample->distance().data(), voxels * sizeof(float));
      hash_.Add(sample->weight().data(), voxels * sizeof(float));
      if (!sample.valid()) return Error{"input batch overwritten while being read"};
      ++received_;
    }
    return Status::Ok();
  }

  nlohmann::json Summary() const override {
    const auto stats = in_->stats();
    return {{"hash", Hex(hash_.value())}, {"batches_received", received_},
            {"dropped_overflow", stats.dropped_overflow}, {"dropped_invalid", invalid()},
            {"lost", stats.lost}};
  }

 private:
  std::unique_ptr<transport::LoanSubscriber<BatchType>> in_;
  Fnv1a hash_;
  uint64_t received_ = 0;
};

}  // namespace

Result<std::unique_ptr<transport::Node>> MakeSourceNode(const SourceConfig& config,
                                                        transport::NodeContext& context) {
  auto out = transport::Publisher<BatchType>::Create(context.participant, kSourceTopic, BatchEndpoint());
  if (!out.ok()) return Error{out.reason()};
  return std::unique_ptr<transport::Node>(
      new SourceNode(config, context.seed, std::move(out).value()));
}

Result<std::unique_ptr<transport::Node>> MakeStageNode(const StageConfig& config,
                                                       transport::NodeContext& context) {
  auto in = transport::LoanSubscriber<BatchType>::Create(context.participant, kSourceTopic,
                                                         BatchEndpoint(), 4);
  if (!in.ok()) return Error{in.reason()};
  auto out = transport::Publisher<BatchType>::Create(context.participant, kStageTopic, BatchEndpoint());
  if (!out.ok()) return Error{out.reason()};
  return std::unique_ptr<transport::Node>(
      new StageNode(config, std::move(in).value(), std::move(out).value()));
}

Result<std::unique_ptr<transport::Node>> MakeSinkNode(const SinkConfig&,
                                                      transport::NodeContext& context) {
  auto in = transport::LoanSubscriber<BatchType>::Create(context.participant, kStageTopic,
                                                         BatchEndpoint(), 4);
  if (!in.ok()) return Error{in.reason()};
  return std::unique_ptr<transport::Node>(new SinkNode(std::move(in).value()));
}

}  // namespace glocal::relay
