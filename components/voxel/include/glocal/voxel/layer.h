#pragma once

// Block-hashed voxel layers: a hash map from block index to a dense block of voxels. Blocks are
// allocated on demand and freed when empty, so memory follows the mapped volume. Iteration over
// the hash map is unordered; anything whose result could depend on the order uses
// SortedBlocks() (IndexLess).

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <unordered_map>
#include <vector>

#include "glocal/voxel/grid.h"

namespace glocal::voxel {

template <class VoxelT>
class Block {
 public:
  Block(const BlockIndex& index, int32_t voxels) : index_(index), voxels_(voxels) {}

  const BlockIndex& index() const { return index_; }
  VoxelT& at(int32_t linear) { return voxels_[linear]; }
  const VoxelT& at(int32_t linear) const { return voxels_[linear]; }
  std::vector<VoxelT>& voxels() { return voxels_; }
  const std::vector<VoxelT>& voxels() const { return voxels_; }
  size_t size() const { return voxels_.size(); }

  // Voxels that hold data (for TSDF blocks: observed at least once). Kept by whoever writes the
  // voxels; a block whose count drops to zero can be freed.
  int32_t used = 0;

 private:
  BlockIndex index_;
  std::vector<VoxelT> voxels_;
};

template <class VoxelT>
class Layer {
 public:
  using BlockType = Block<VoxelT>;

  explicit Layer(const LayerConfig& config) : config_(config), grid_(config) {}
  Layer(const Layer& other) : config_(other.config_), grid_(other.grid_) { CopyBlocksFrom(other); }
  Layer& operator=(const Layer& other) {
    if (this != &other) {
      config_ = other.config_;
      grid_ = other.grid_;
      blocks_.clear();
      CopyBlocksFrom(other);
    }
    return *this;
  }
  Layer(Layer&&) noexcept = default;
  Layer& operator=(Layer&&) noexcept = default;

  const LayerConfig& config() const { return config_; }
  const Grid& grid() const { return grid_; }

  BlockType* Find(const BlockIndex& b) {
    auto it = blocks_.find(b);
    return it == blocks_.end() ? nullptr : it->second.get();
  }
  const BlockType* Find(const BlockIndex& b) const {
    auto it = blocks_.find(b);
    return it == blocks_.end() ? nullptr : it->second.get();
  }
  // The block, allocated with default voxels if absent.
  BlockType& Allocate(const BlockIndex& b) {
    auto& slot = blocks_[b];
    if (!slot) slot = std::make_unique<BlockType>(b, grid_.voxels_per_block());
    return *slot;
  }
  bool Remove(const BlockIndex& b) { return blocks_.erase(b) > 0; }
  void Clear() { blocks_.clear(); }

  const VoxelT* FindVoxel(const VoxelIndex& v) const {
    const BlockType* block = Find(grid_.BlockOf(v));
    return block ? &block->at(grid_.Linear(grid_.LocalOf(v))) : nullptr;
  }
  VoxelT* FindVoxel(const VoxelIndex& v) {
    BlockType* block = Find(grid_.BlockOf(v));
    return block ? &block->at(grid_.Linear(grid_.LocalOf(v))) : nullptr;
  }

  size_t num_blocks() const { return blocks_.size(); }
  bool empty() const { return blocks_.empty(); }
  size_t MemoryBytes() const {
    return blocks_.size() * (sizeof(BlockType) + sizeof(VoxelT) * grid_.voxels_per_block());
  }

  // Every block index in IndexLess order.
  std::vector<BlockIndex> SortedBlocks() const {
    std::vector<BlockIndex> out;
    out.reserve(blocks_.size());
    for (const auto& [index, block] : blocks_) out.push_back(index);
    std::sort(out.begin(), out.end(), IndexLess);
    return out;
  }
  // Unordered visit; f(const BlockType&) or f(BlockType&).
  template <class F>
  void ForEachBlock(F&& f) const {
    for (const auto& [index, block] : blocks_) f(static_cast<const BlockType&>(*block));
  }
  template <class F>
  void ForEachBlock(F&& f) {
    for (auto& [index, block] : blocks_) f(*block);
  }

 private:
  void CopyBlocksFrom(const Layer& other) {
    blocks_.reserve(other.blocks_.size());
    for (const auto& [index, block] : other.blocks_) {
      blocks_.emplace(index, std::make_unique<BlockType>(*block));
    }
  }

  LayerConfig config_;
  Grid grid_;
  std::unordered_map<BlockIndex, std::unique_ptr<BlockType>, IndexHash> blocks_;
};

}  // namespace glocal::voxel
