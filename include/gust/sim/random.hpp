// Needs C++ exceptions (offline code: simulator); #errors without them.
// Deterministic, platform-independent random numbers for the simulator: xoshiro256** (Blackman
// & Vigna 2018) seeded through splitmix64, with uniform and Box–Muller normal variates written
// out here. std::normal_distribution is implementation-defined, so it would make "same seed,
// byte-identical CSV" hold only per standard library; this generator gives the same stream on
// every compiler and architecture (x86-64, ARM).
#pragma once

#include "gust/core/exceptions.hpp"

#include <cmath>
#include <cstdint>

namespace gust::sim {

class Random {
 public:
  explicit Random(std::uint64_t seed = 1) { reseed(seed); }

  void reseed(std::uint64_t seed) {
    std::uint64_t x = seed;
    for (auto& s : s_) s = splitmix64(x);
    has_spare_ = false;
  }

  /// Independent stream derived from this one's seed and a stream id (for per-module noise, so
  /// adding a module does not shift the noise of the others).
  static Random stream(std::uint64_t seed, std::uint64_t id) {
    std::uint64_t x = seed ^ (0x9E3779B97F4A7C15ull * (id + 1));
    return Random(splitmix64(x));
  }

  std::uint64_t next_u64() noexcept {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  /// Uniform in [0, 1) with 53 random bits.
  double uniform() noexcept { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }

  /// Standard normal variate (Box–Muller; the second value of each pair is kept).
  double normal() noexcept {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = uniform();
    while (u1 <= 0.0) u1 = uniform();
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double a = 6.283185307179586476925 * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }
  double normal(double sigma) noexcept { return sigma * normal(); }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }
  static std::uint64_t splitmix64(std::uint64_t& x) noexcept {
    std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

  std::uint64_t s_[4]{};
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace gust::sim
