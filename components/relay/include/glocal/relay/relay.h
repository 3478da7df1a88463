#pragma once

// The relay chain: a diagnostic graph that exercises the platform end to end (lockstep barrier,
// zero-copy block batches, supervision) before the real components exist. A source emits a
// seeded voxel payload every step, a stage filters it across steps, a sink hashes everything
// it receives together with the step it received it in. The sink's hash is identical for the
// same seed whatever the process layout, which is what the determinism tests compare.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "glocal/common/config.h"

namespace glocal::relay {

inline constexpr uint32_t kVoxelsPerBlock = 4096;
inline constexpr uint32_t kMaxBlocksPerBatch = 128;

struct SourceConfig {
  uint32_t blocks_per_step = 4;

  template <class V>
  void VisitFields(V& v) {
    v("blocks_per_step", blocks_per_step, "voxel blocks (4096 voxels) emitted per step");
  }
  void Validate(ConfigErrors& e) const {
    e.Check(blocks_per_step >= 1 && blocks_per_step <= kMaxBlocksPerBatch, "blocks_per_step",
            blocks_per_step, "must be in [1, 128]");
  }
};

struct StageConfig {
  double gain = 0.5;

  template <class V>
  void VisitFields(V& v) {
    v("gain", gain, "weight of the newest input in the per-voxel low-pass filter, (0, 1]");
  }
  void Validate(ConfigErrors& e) const {
    e.Check(gain > 0.0 && gain <= 1.0, "gain", gain, "must be in (0, 1]");
  }
};

struct SinkConfig {
  template <class V>
  void VisitFields(V&) {}
};

// The payload of `step`: a pure function of (seed, step, voxel index).
void FillPayload(uint64_t seed, uint64_t step, std::span<float> distance, std::span<float> weight);

// Per-voxel low-pass filter across steps: state <- (1 - gain) * state + gain * input.
class Smoother {
 public:
  explicit Smoother(double gain) : gain_(static_cast<float>(gain)) {}
  void Apply(std::span<float> values);

 private:
  float gain_;
  std::vector<float> state_;
};

// FNV-1a, 64 bit: a stable hash of everything the sink saw.
class Fnv1a {
 public:
  void Add(const void* data, size_t bytes);
  template <class T>
  void AddValue(const T& value) {
    Add(&value, sizeof(value));
  }
  uint64_t value() const { return hash_; }

 private:
  uint64_t hash_ = 0xcbf29ce484222325ULL;
};

}  // namespace glocal::relay
