#include "glocal/voxel/wire/submap_assembler.h"

#include <cmath>
#include <string>

#include "glocal/transport/convert.h"

namespace glocal::voxel::wire {

namespace mapping = glocal_msgs::mapping;

nlohmann::json AssemblerStats::ToJson() const {
  return {{"headers", headers},       {"batches", batches},   {"invalid", invalid},
          {"duplicates", duplicates}, {"restarts", restarts}, {"completed", completed}};
}

SubmapAssembler::SubmapAssembler(const voxel::LayerConfig& layer) : layer_(layer) {}

void SubmapAssembler::SetCompletedThrough(uint32_t id) { completed_through_ = id; }

bool SubmapAssembler::Done(uint32_t id) const {
  return (completed_through_ && id <= *completed_through_) || completed_.contains(id);
}

SubmapAssembler::Pending& SubmapAssembler::Slot(uint32_t id) {
  return pending_.try_emplace(id, layer_).first->second;
}

namespace {

bool Rigid(const Transform& T) {
  return T.matrix().allFinite() &&
         (T.linear().transpose() * T.linear() - Eigen::Matrix3d::Identity()).norm() < 1e-6;
}

}  // namespace

Status SubmapAssembler::AddHeader(const mapping::Submap& m) {
  ++stats_.headers;
  const uint32_t id = m.submap_id();
  const auto invalid = [&](const std::string& why) -> Status {
    ++stats_.invalid;
    return Error{"submap " + std::to_string(id) + ": " + why};
  };
  if (Done(id)) {
    ++stats_.duplicates;
    return Status::Ok();
  }
  if (m.num_scans() == 0 || m.num_scans() > mapping::kMaxSubmapScans) {
    return invalid("num_scans " + std::to_string(m.num_scans()) + " is not in [1, " +
                   std::to_string(mapping::kMaxSubmapScans) + "]");
  }
  voxel::Submap s{.id = id,
                  .start = transport::FromWire(m.start()),
                  .end = transport::FromWire(m.end()),
                  .T_O_M = transport::FromWire(m.T_O_M()),
                  .scan_stamps = {},
                  .T_O_S = {},
                  .tsdf = voxel::TsdfLayer(layer_)};
  if (!s.T_O_M.position().allFinite() || !std::isfinite(s.T_O_M.yaw())) {
    return invalid("T_O_M is not finite");
  }
  for (uint32_t i = 0; i < m.num_scans(); ++i) {
    const SimTime stamp = transport::FromWire(m.scan_stamps()[i]);
    if (!s.scan_stamps.empty() && stamp <= s.scan_stamps.back()) {
      return invalid("scan stamps are not increasing at scan " + std::to_string(i));
    }
    const Transform T = transport::FromWire(m.T_O_S()[i]);
    if (!Rigid(T)) return invalid("T_O_S of scan " + std::to_string(i) + " is not a rigid pose");
    s.scan_stamps.push_back(stamp);
    s.T_O_S.push_back(T);
  }
  if (s.scan_stamps.front() != s.start || s.scan_stamps.back() != s.end) {
    return invalid("start/end do not match the first/last scan stamps");
  }
  Pending& p = Slot(id);
  p.header = std::move(s);
  p.expected_blocks = m.num_blocks();
  MoveIfComplete(id);
  return Status::Ok();
}

Status SubmapAssembler::AddBatch(const TsdfBatch& batch) {
  ++stats_.batches;
  const uint32_t id = batch.map_id();
  if (Status s = ValidateBatch(batch, static_cast<float>(layer_.voxel_size_m)); !s.ok()) {
    ++stats_.invalid;
    return Error{"submap " + std::to_string(id) + " blocks: " + s.reason()};
  }
  if (Done(id)) {
    ++stats_.duplicates;
    return Status::Ok();
  }
  if (batch.kind() != mapping::BATCH_UPDATE) {
    ++stats_.invalid;
    return Error{"submap " + std::to_string(id) + " blocks: a removal batch in a submap stream"};
  }
  Pending& p = Slot(id);
  const bool starts = batch.batch_index() == 0;
  if (starts || batch.update_seq() != p.update_seq || batch.batch_index() != p.next_index) {
    if (p.next_index != 0 || p.blocks_complete || !starts) ++stats_.restarts;
    p.blocks.Clear();
    p.blocks_complete = false;
    p.next_index = 0;
    if (!starts) return Status::Ok();  // joined mid-update: wait for the next complete one
  }
  p.update_seq = batch.update_seq();
  ApplyBatch(batch, p.blocks);
  p.next_index = batch.batch_index() + 1;
  if (p.next_index == batch.batch_count()) {
    p.blocks_complete = true;
    p.next_index = 0;
    MoveIfComplete(id);
  }
  return Status::Ok();
}

void SubmapAssembler::MoveIfComplete(uint32_t id) {
  auto it = pending_.find(id);
  Pending& p = it->second;
  if (!p.header || !p.blocks_complete) return;
  if (p.blocks.num_blocks() != p.expected_blocks) return;  // a repeated update may follow
  voxel::Submap s = std::move(*p.header);
  s.tsdf = ToTsdfLayer(p.blocks);
  pending_.erase(it);
  completed_.insert(id);
  complete_.push_back(std::move(s));
  ++stats_.completed;
}

std::vector<voxel::Submap> SubmapAssembler::TakeComplete() {
  std::vector<voxel::Submap> out;
  out.swap(complete_);
  std::sort(out.begin(), out.end(),
            [](const voxel::Submap& a, const voxel::Submap& b) { return a.id < b.id; });
  return out;
}

}  // namespace glocal::voxel::wire
