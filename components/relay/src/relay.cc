#include "glocal/relay/relay.h"

#include <algorithm>

namespace glocal::relay {

namespace {
uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}
float UnitFloat(uint64_t bits) { return static_cast<float>(bits >> 40) * (1.0f / 16777216.0f); }
}  // namespace

void FillPayload(uint64_t seed, uint64_t step, std::span<float> distance, std::span<float> weight) {
  const uint64_t base = SplitMix64(seed ^ SplitMix64(step));
  for (size_t i = 0; i < distance.size(); ++i) {
    const uint64_t r = SplitMix64(base + i);
    distance[i] = 2.0f * UnitFloat(r) - 1.0f;
    if (i < weight.size()) weight[i] = 1.0f + UnitFloat(SplitMix64(r));
  }
}

void Smoother::Apply(std::span<float> values) {
  if (state_.size() < values.size()) state_.resize(values.size(), 0.0f);
  for (size_t i = 0; i < values.size(); ++i) {
    state_[i] = (1.0f - gain_) * state_[i] + gain_ * values[i];
    values[i] = state_[i];
  }
}

void Fnv1a::Add(const void* data, size_t bytes) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < bytes; ++i) {
    hash_ ^= p[i];
    hash_ *= 0x100000001b3ULL;
  }
}

}  // namespace glocal::relay
