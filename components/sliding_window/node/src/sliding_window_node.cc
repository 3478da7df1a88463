#include "glocal/sliding_window/node/sliding_window_node.h"

#include <chrono>
#include <deque>
#include <filesystem>
#include <optional>

#include <spdlog/spdlog.h>

#include "glocal/transport/convert.h"
#include "glocal/transport/publisher.h"
#include "glocal/transport/subscriber.h"
#include "glocal/transport/topics.h"
#include "glocal/voxel/export.h"
#include "glocal/voxel/wire/batch_stream.h"
#include "glocal_msgs/mappingPubSubTypes.h"
#include "glocal_msgs/sensingPubSubTypes.h"

namespace glocal::sliding_window {

namespace {

using voxel::wire::BatchEndpoint;
using voxel::wire::BatchStream;
using voxel::wire::kBlocksPerBatch;
using voxel::wire::WireHash;
namespace mapping = glocal_msgs::mapping;
using ScanType = glocal_msgs::sensing::LidarScanPubSubType;
using TsdfType = mapping::TsdfBlockBatchPubSubType;
using EsdfType = mapping::EsdfBlockBatchPubSubType;
using SubmapType = mapping::SubmapPubSubType;

constexpr uint32_t kWindowMapId = 0;
// Below the simulator's scan writer depth (8), so no slot is reused while queued here.
constexpr size_t kScanQueue = 4;

double Ms(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

class SlidingWindowNode final : public transport::Node {
 public:
  SlidingWindowNode(const SlidingWindowConfig& config, std::filesystem::path run_dir,
                    std::unique_ptr<transport::LoanSubscriber<ScanType>> scans,
                    std::unique_ptr<transport::Publisher<TsdfType>> tsdf,
                    std::unique_ptr<transport::Publisher<EsdfType>> esdf,
                    std::unique_ptr<transport::Publisher<SubmapType>> submap,
                    std::unique_ptr<transport::Publisher<TsdfType>> submap_blocks)
      : run_dir_(std::move(run_dir)),
        window_(config),
        scans_(std::move(scans)),
        tsdf_(std::move(tsdf), config.publish.max_batches_per_step),
        esdf_(std::move(esdf), config.publish.max_batches_per_step),
        submap_(std::move(submap)),
        submap_blocks_(std::move(submap_blocks), config.publish.max_batches_per_step),
        resend_submaps_(static_cast<size_t>(config.publish.resend_submaps)) {}

  Status Step(const transport::Tick& tick) override {
    for (auto& sample : scans_->TakeBefore(tick.time)) {
      ConsumeScan(sample);
    }
    window_.Advance(tick.time);

    if (window_.EsdfDue(tick.time)) {
      const auto t0 = std::chrono::steady_clock::now();
      window_.UpdateEsdf(tick.time);
      esdf_ms_ += Ms(std::chrono::steady_clock::now() - t0);
      // TSDF and ESDF updates are planned together, so a consumer sees matching layers.
      if (tsdf_.idle()) {
        BlockChanges c = window_.TakeTsdfChanges();
        tsdf_.Plan(window_.tsdf(), std::move(c.changed), std::move(c.removed), kWindowMapId);
      }
      if (esdf_.idle()) {
        BlockChanges c = window_.TakeEsdfChanges();
        esdf_.Plan(window_.esdf(), std::move(c.changed), std::move(c.removed), kWindowMapId);
      }
    }
    if (Status s = tsdf_.Send(window_.tsdf(), tick.time, glocal_msgs::common::FRAME_ODOMETRY);
        !s.ok()) {
      return s;
    }
    if (Status s = esdf_.Send(window_.esdf(), tick.time, glocal_msgs::common::FRAME_ODOMETRY);
        !s.ok()) {
      return s;
    }

    // A submap reader that matched since the last step may be a restarted consumer: the newest
    // submaps go out again (consumers drop the ones they already hold).
    if (const uint64_t matched = submap_->matched_readers_total(); matched != submap_matched_) {
      submap_matched_ = matched;
      for (const Submap& recent : recent_submaps_) {
        if (Status s = PublishSubmap(recent, tick.time); !s.ok()) return s;
        pending_submaps_.push_back(recent);
        ++submaps_resent_;
      }
    }
    if (std::optional<Submap> cut = window_.CutSubmapIfDue(tick.time)) {
      if (Status s = PublishSubmap(*cut, tick.time); !s.ok()) return s;
      if (resend_submaps_ > 0) {
        recent_submaps_.push_back(*cut);
        if (recent_submaps_.size() > resend_submaps_) recent_submaps_.pop_front();
      }
      pending_submaps_.push_back(std::move(*cut));
    }
    // Submap blocks: one submap at a time, in id order, each a complete update of its map id.
    while (!pending_submaps_.empty()) {
      Submap& front = pending_submaps_.front();
      if (submap_blocks_.idle() && !front_planned_) {
        submap_blocks_.Plan(front.tsdf, front.tsdf.SortedBlocks(), {}, front.id,
                            /*force_snapshot=*/true);
        front_planned_ = true;
      }
      if (Status s = submap_blocks_.Send(front.tsdf, tick.time, glocal_msgs::common::FRAME_SUBMAP);
          !s.ok()) {
        return s;
      }
      if (!submap_blocks_.idle()) break;
      pending_submaps_.pop_front();
      front_planned_ = false;
    }
    return Status::Ok();
  }

  // The final window for people to look at (mesh PLY, TSDF voxels as PCD), and the hashes of
  // its wire content, which mirrors of it can be compared with.
  Status Finish() override {
    final_tsdf_hash_ = WireHash(window_.tsdf());
    final_esdf_hash_ = WireHash(window_.esdf());
    if (run_dir_.empty()) return Status::Ok();
    const std::filesystem::path dir = run_dir_ / "maps";
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return Error{"cannot create " + dir.string() + ": " + ec.message()};
    if (Status s =
            voxel::WriteMeshPly(window_.tsdf(), voxel::MeshConfig{}, dir / "window_mesh.ply");
        !s.ok()) {
      return s;
    }
    return voxel::WriteTsdfPcd(window_.tsdf(), dir / "window_tsdf.pcd");
  }

  nlohmann::json Summary() const override {
    const WindowStats& s = window_.stats();
    const transport::QueueStats q = scans_->stats();
    return {{"scans_integrated", s.scans_integrated},
            {"scans_expired", s.scans_expired},
            {"scans_rejected_stale", s.scans_rejected_stale},
            {"scans_rejected_bad_pose", s.scans_rejected_bad_pose},
            {"scans_rejected_malformed", scans_malformed_},
            {"scans_overwritten", scans_overwritten_},
            {"scan_queue", {{"received", q.received}, {"dropped_overflow", q.dropped_overflow}}},
            {"points_non_finite", s.points_non_finite},
            {"points_too_close", s.points_too_close},
            {"points_out_of_fov", s.points_out_of_fov},
            {"voxel_updates", s.voxel_updates},
            {"esdf_updates", s.esdf_updates},
            {"submaps", s.submaps},
            {"window_scans", window_.num_scans()},
            {"window_blocks", window_.tsdf().num_blocks()},
            {"peak_blocks", s.peak_blocks},
            {"peak_scans", s.peak_scans},
            {"peak_tsdf_mb", static_cast<double>(s.peak_blocks) * sizeof(voxel::TsdfVoxel) *
                                 window_.tsdf().grid().voxels_per_block() / 1e6},
            {"integrate_ms", integrate_ms_},
            {"esdf_ms", esdf_ms_},
            {"final_tsdf_hash", final_tsdf_hash_},
            {"final_esdf_hash", final_esdf_hash_},
            {"tsdf_stream", tsdf_.Summary()},
            {"esdf_stream", esdf_.Summary()},
            {"submap_stream", submap_blocks_.Summary()},
            {"submaps_resent", submaps_resent_}};
  }

 private:
  void ConsumeScan(const transport::LoanSubscriber<ScanType>::Sample& sample) {
    const glocal_msgs::sensing::LidarScan& m = *sample;
    const uint32_t n = m.num_points();
    if (n > glocal_msgs::sensing::kMaxLidarPoints) {
      ++scans_malformed_;
      spdlog::warn("sliding window: dropped a scan with num_points {} > {}", n,
                   glocal_msgs::sensing::kMaxLidarPoints);
      return;
    }
    const SimTime stamp = transport::FromWire(m.header().stamp());
    const Transform T_O_S = transport::FromWire(m.T_O_S());
    points_.resize(n);
    for (uint32_t i = 0; i < n; ++i) points_[i] = Eigen::Vector3f(m.x()[i], m.y()[i], m.z()[i]);
    // The writer may reuse the slot while we copy: check after reading.
    if (!sample.valid()) {
      ++scans_overwritten_;
      spdlog::warn("sliding window: scan at {:.2f} s was overwritten while being read; skipped",
                   stamp.seconds());
      return;
    }
    const auto t0 = std::chrono::steady_clock::now();
    Status s = window_.AddScan(stamp, T_O_S, points_);
    integrate_ms_ += Ms(std::chrono::steady_clock::now() - t0);
    if (!s.ok()) spdlog::warn("sliding window: {}", s.reason());
  }

  Status PublishSubmap(const Submap& submap, SimTime stamp) {
    auto message = std::make_unique<mapping::Submap>();
    mapping::Submap& m = *message;
    m.header().stamp(transport::ToWire(stamp));
    m.header().frame(glocal_msgs::common::FRAME_ODOMETRY);
    m.header().seq(submap.id);
    m.submap_id(submap.id);
    m.T_O_M(transport::ToWire(submap.T_O_M));
    m.start(transport::ToWire(submap.start));
    m.end(transport::ToWire(submap.end));
    m.num_blocks(static_cast<uint32_t>(submap.tsdf.num_blocks()));
    m.num_batches(static_cast<uint32_t>(
        std::max<size_t>(1, (submap.tsdf.num_blocks() + kBlocksPerBatch - 1) / kBlocksPerBatch)));
    m.num_scans(static_cast<uint32_t>(submap.T_O_S.size()));
    for (size_t i = 0; i < submap.T_O_S.size(); ++i) {
      m.scan_stamps()[i] = transport::ToWire(submap.scan_stamps[i]);
      m.T_O_S()[i] = transport::ToWire(submap.T_O_S[i]);
    }
    spdlog::info("submap {}: {:.1f}-{:.1f} s, {} scans, {} blocks", submap.id,
                 submap.start.seconds(), submap.end.seconds(), submap.T_O_S.size(),
                 submap.tsdf.num_blocks());
    return submap_->Write(m);
  }

  std::filesystem::path run_dir_;
  SlidingWindow window_;
  std::unique_ptr<transport::LoanSubscriber<ScanType>> scans_;
  BatchStream<TsdfType, voxel::TsdfLayer> tsdf_;
  BatchStream<EsdfType, voxel::EsdfLayer> esdf_;
  std::unique_ptr<transport::Publisher<SubmapType>> submap_;
  BatchStream<TsdfType, voxel::TsdfLayer> submap_blocks_;
  std::deque<Submap> pending_submaps_;
  size_t resend_submaps_;
  std::deque<Submap> recent_submaps_;  // the newest resend_submaps_ submaps
  uint64_t submap_matched_ = 0;
  uint64_t submaps_resent_ = 0;
  bool front_planned_ = false;
  std::vector<Eigen::Vector3f> points_;
  uint64_t scans_malformed_ = 0;
  uint64_t scans_overwritten_ = 0;
  double integrate_ms_ = 0.0;
  double esdf_ms_ = 0.0;
  uint64_t final_tsdf_hash_ = 0;
  uint64_t final_esdf_hash_ = 0;
};

}  // namespace

Result<std::unique_ptr<transport::Node>> MakeSlidingWindowNode(const SlidingWindowConfig& config,
                                                               transport::NodeContext& context) {
  if (config.layer.voxels_per_side != static_cast<int32_t>(mapping::kVoxelsPerSide)) {
    return Error{"layer.voxels_per_side " + std::to_string(config.layer.voxels_per_side) +
                 ": the block batches on the wire hold blocks of " +
                 std::to_string(mapping::kVoxelsPerSide) + " voxels per side"};
  }
  auto scans = transport::LoanSubscriber<ScanType>::Create(
      context.participant, topics::kLidarScan, transport::EndpointOptions{}, kScanQueue);
  if (!scans.ok()) return Error{scans.reason()};
  const int32_t per_step = config.publish.max_batches_per_step;
  auto tsdf = transport::Publisher<TsdfType>::Create(context.participant, topics::kWindowTsdf,
                                                     BatchEndpoint(per_step));
  if (!tsdf.ok()) return Error{tsdf.reason()};
  auto esdf = transport::Publisher<EsdfType>::Create(context.participant, topics::kWindowEsdf,
                                                     BatchEndpoint(per_step));
  if (!esdf.ok()) return Error{esdf.reason()};
  transport::EndpointOptions submap_options;
  submap_options.depth = 4 + config.publish.resend_submaps;  // a resend comes in one step
  auto submap = transport::Publisher<SubmapType>::Create(context.participant, topics::kSubmap,
                                                         submap_options);
  if (!submap.ok()) return Error{submap.reason()};
  auto submap_blocks = transport::Publisher<TsdfType>::Create(
      context.participant, topics::kSubmapBlocks, BatchEndpoint(per_step));
  if (!submap_blocks.ok()) return Error{submap_blocks.reason()};
  return std::unique_ptr<transport::Node>(std::make_unique<SlidingWindowNode>(
      config, context.run_dir, std::move(scans).value(), std::move(tsdf).value(),
      std::move(esdf).value(), std::move(submap).value(), std::move(submap_blocks).value()));
}

}  // namespace glocal::sliding_window
