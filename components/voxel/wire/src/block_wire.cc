#include "glocal/voxel/wire/block_wire.h"

#include <cmath>

#include "glocal/common/fnv.h"

namespace glocal::voxel::wire {

namespace mapping = glocal_msgs::mapping;

namespace {

constexpr int32_t kVoxels = static_cast<int32_t>(mapping::kVoxelsPerBlock);

template <class Batch, class Layer, class WriteVoxels>
void Fill(const Layer& layer, std::span<const voxel::BlockIndex> blocks, Batch& batch,
          WriteVoxels&& write) {
  batch.kind(mapping::BATCH_UPDATE);
  batch.voxel_size_m(static_cast<float>(layer.grid().voxel_size()));
  uint32_t n = 0;
  for (const voxel::BlockIndex& b : blocks) {
    const auto* block = layer.Find(b);
    if (block == nullptr) continue;
    batch.block_x()[n] = b.x();
    batch.block_y()[n] = b.y();
    batch.block_z()[n] = b.z();
    write(*block, static_cast<size_t>(n) * kVoxels);
    ++n;
  }
  batch.num_blocks(n);
}

template <class Batch>
Status ValidateCommon(const Batch& b, float voxel_size_m) {
  if (b.num_blocks() > mapping::kMaxBlocksPerBatch) {
    return Error{"num_blocks " + std::to_string(b.num_blocks()) + " exceeds " +
                 std::to_string(mapping::kMaxBlocksPerBatch)};
  }
  if (b.kind() != mapping::BATCH_UPDATE && b.kind() != mapping::BATCH_REMOVE) {
    return Error{"kind " + std::to_string(b.kind()) + " is neither BATCH_UPDATE nor BATCH_REMOVE"};
  }
  if (b.batch_count() == 0 || b.batch_index() >= b.batch_count()) {
    return Error{"batch_index " + std::to_string(b.batch_index()) + " is not below batch_count " +
                 std::to_string(b.batch_count())};
  }
  if (b.voxel_size_m() != voxel_size_m) {
    return Error{"voxel_size_m " + std::to_string(b.voxel_size_m()) +
                 " differs from the reader's " + std::to_string(voxel_size_m)};
  }
  return Status::Ok();
}

template <class Batch, class Layer>
void ApplyRemoveOrBlocks(const Batch& batch, Layer& layer, auto&& read) {
  for (uint32_t i = 0; i < batch.num_blocks(); ++i) {
    const voxel::BlockIndex b(batch.block_x()[i], batch.block_y()[i], batch.block_z()[i]);
    if (batch.kind() == mapping::BATCH_REMOVE) {
      layer.Remove(b);
      continue;
    }
    auto& block = layer.Allocate(b);
    block.used = read(block, static_cast<size_t>(i) * kVoxels);
  }
}

}  // namespace

voxel::TsdfVoxel ToTsdfVoxel(const TsdfWireVoxel& v) {
  voxel::TsdfVoxel out;
  out.weight = static_cast<int32_t>(std::lround(static_cast<double>(v.weight) * voxel::kWeightScale));
  if (out.weight <= 0) return voxel::TsdfVoxel{};
  out.weighted_distance = std::llround(static_cast<double>(v.distance_m) * out.weight *
                                       voxel::kDistanceScale);
  out.observations = 1;
  return out;
}

voxel::TsdfLayer ToTsdfLayer(const TsdfWireLayer& layer) {
  voxel::TsdfLayer out(layer.config());
  layer.ForEachBlock([&](const auto& block) {
    voxel::TsdfBlock& b = out.Allocate(block.index());
    for (int32_t v = 0; v < layer.grid().voxels_per_block(); ++v) b.at(v) = ToTsdfVoxel(block.at(v));
    b.used = block.used;
  });
  return out;
}

void FillBatch(const voxel::TsdfLayer& layer, std::span<const voxel::BlockIndex> blocks,
               TsdfBatch& batch) {
  Fill(layer, blocks, batch, [&](const voxel::TsdfBlock& block, size_t offset) {
    for (int32_t v = 0; v < kVoxels; ++v) {
      const voxel::TsdfVoxel& voxel = block.at(v);
      batch.distance()[offset + v] = voxel.distance_m();
      batch.weight()[offset + v] = voxel.weight_value();
    }
  });
}

void FillBatch(const voxel::EsdfLayer& layer, std::span<const voxel::BlockIndex> blocks,
               EsdfBatch& batch) {
  Fill(layer, blocks, batch, [&](const voxel::EsdfBlock& block, size_t offset) {
    for (int32_t v = 0; v < kVoxels; ++v) {
      const voxel::EsdfVoxel& voxel = block.at(v);
      batch.distance()[offset + v] = voxel.distance_m;
      batch.conservative_distance()[offset + v] = voxel.conservative_distance_m;
      batch.state()[offset + v] = static_cast<uint8_t>(voxel.state);
    }
  });
}

Status ValidateBatch(const TsdfBatch& b, float voxel_size_m) {
  if (Status s = ValidateCommon(b, voxel_size_m); !s.ok()) return s;
  if (b.kind() == mapping::BATCH_REMOVE) return Status::Ok();
  const size_t n = static_cast<size_t>(b.num_blocks()) * kVoxels;
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(b.distance()[i]) || !std::isfinite(b.weight()[i]) || b.weight()[i] < 0) {
      return Error{"voxel " + std::to_string(i) +
                   " has a non-finite distance or a weight that is "
                   "not finite and >= 0"};
    }
  }
  return Status::Ok();
}

Status ValidateBatch(const EsdfBatch& b, float voxel_size_m) {
  if (Status s = ValidateCommon(b, voxel_size_m); !s.ok()) return s;
  if (b.kind() == mapping::BATCH_REMOVE) return Status::Ok();
  const size_t n = static_cast<size_t>(b.num_blocks()) * kVoxels;
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(b.distance()[i]) || !std::isfinite(b.conservative_distance()[i])) {
      return Error{"voxel " + std::to_string(i) + " has a non-finite distance"};
    }
    if (b.state()[i] > mapping::VOXEL_OCCUPIED) {
      return Error{"voxel " + std::to_string(i) + " has state " + std::to_string(b.state()[i]) +
                   ", not a VoxelState"};
    }
  }
  return Status::Ok();
}

void ApplyBatch(const TsdfBatch& batch, TsdfWireLayer& layer) {
  ApplyRemoveOrBlocks(batch, layer, [&](voxel::Block<TsdfWireVoxel>& block, size_t offset) {
    int32_t used = 0;
    for (int32_t v = 0; v < kVoxels; ++v) {
      TsdfWireVoxel& voxel = block.at(v);
      voxel.distance_m = batch.distance()[offset + v];
      voxel.weight = batch.weight()[offset + v];
      used += voxel.observed();
    }
    return used;
  });
}

void ApplyBatch(const EsdfBatch& batch, voxel::EsdfLayer& layer) {
  ApplyRemoveOrBlocks(batch, layer, [&](voxel::EsdfBlock& block, size_t offset) {
    int32_t used = 0;
    for (int32_t v = 0; v < kVoxels; ++v) {
      voxel::EsdfVoxel& voxel = block.at(v);
      voxel.distance_m = batch.distance()[offset + v];
      voxel.conservative_distance_m = batch.conservative_distance()[offset + v];
      voxel.state = static_cast<voxel::VoxelState>(batch.state()[offset + v]);
      used += voxel.state != voxel::VoxelState::kUnknown;
    }
    return used;
  });
}

namespace {

template <class Layer, class AddVoxel>
uint64_t Hash(const Layer& layer, AddVoxel&& add_voxel) {
  Fnv1a fnv;
  for (const voxel::BlockIndex& b : layer.SortedBlocks()) {
    fnv.Add(b.x());
    fnv.Add(b.y());
    fnv.Add(b.z());
    for (const auto& v : layer.Find(b)->voxels()) add_voxel(fnv, v);
  }
  return fnv.value();
}

}  // namespace

uint64_t WireHash(const voxel::TsdfLayer& layer) {
  return Hash(layer, [](Fnv1a& f, const voxel::TsdfVoxel& v) {
    f.Add(v.distance_m());
    f.Add(v.weight_value());
  });
}
uint64_t WireHash(const TsdfWireLayer& layer) {
  return Hash(layer, [](Fnv1a& f, const TsdfWireVoxel& v) {
    f.Add(v.distance_m);
    f.Add(v.weight);
  });
}
uint64_t WireHash(const voxel::EsdfLayer& layer) {
  return Hash(layer, [](Fnv1a& f, const voxel::EsdfVoxel& v) {
    f.Add(v.distance_m);
    f.Add(v.conservative_distance_m);
    f.Add(static_cast<uint8_t>(v.state));
  });
}

}  // namespace glocal::voxel::wire
