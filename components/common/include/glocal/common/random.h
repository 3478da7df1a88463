#pragma once

// Seeded randomness. A run has one seed; every consumer draws from its own stream derived
// from (seed, stream name), so adding noise somewhere never shifts another stream's draws and
// the same seed always gives the same run. Distributions are written out here rather than
// taken from <random>, whose normal distribution is not specified bit for bit.

#include <cstdint>
#include <string_view>

namespace glocal {

// SplitMix64 step: a good 64-bit mix, used to derive stream seeds.
uint64_t SplitMix64(uint64_t x);

class Rng {
 public:
  // The stream `name` of the run seeded with `seed`.
  Rng(uint64_t seed, std::string_view name);
  explicit Rng(uint64_t state) : state_(state) {}

  uint64_t NextU64();  // xoshiro-style 64 bits (SplitMix64 sequence)
  double Uniform();    // [0, 1)
  double Uniform(double lo, double hi);
  double Normal(double mean, double sigma);  // Box-Muller, both values used in turn
  // Normal re-drawn until within mean +- n_sigmas * sigma (sigma 0: mean).
  double TruncatedNormal(double mean, double sigma, double n_sigmas);
  bool Bernoulli(double p);
  uint64_t UniformIndex(uint64_t n);  // [0, n), n > 0, unbiased

 private:
  uint64_t state_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace glocal
