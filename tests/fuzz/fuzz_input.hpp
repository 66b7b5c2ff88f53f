// Shared by the libFuzzer targets of tests/fuzz (not part of the library or of the default
// build): a reader that turns the fuzz bytes into operations and arbitrary doubles, and the
// invariant check that stops the run.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>

#include "gust/core/assert.hpp"
#include "gust/core/status.hpp"

// A violated invariant: say which, then trap (libFuzzer saves the input as a crash).
#define GUST_FUZZ_CHECK(cond)                                                            \
  do {                                                                                   \
    if (!(cond)) {                                                                       \
      std::fprintf(stderr, "gust fuzz invariant violated: %s (%s:%d)\n", #cond, __FILE__, \
                   __LINE__);                                                            \
      __builtin_trap();                                                                  \
    }                                                                                    \
  } while (0)

namespace gust_fuzz {

namespace detail {
// The library's internal invariants (GUST_ASSERT, enabled in these -O1 builds) are findings too.
[[noreturn]] inline void trap_on_assert(const char* expression, const char* message, const char* file, int line) {
  std::fprintf(stderr, "gust assertion failed: %s (%s) at %s:%d\n", expression, message, file, line);
  __builtin_trap();
}
inline const bool kAssertsTrap = (gust::set_assert_handler(&trap_on_assert), true);
}  // namespace detail

/// The fuzz bytes, consumed front to back; past the end every read returns zeros.
class Input {
 public:
  Input(const std::uint8_t* data, std::size_t size) : p_(data), n_(size) {}

  bool empty() const { return i_ >= n_; }
  std::uint8_t byte() { return i_ < n_ ? p_[i_++] : 0; }
  std::uint16_t u16() { return static_cast<std::uint16_t>(byte() | (byte() << 8)); }
  bool flag() { return (byte() & 1u) != 0; }
  /// An integer in [lo, hi].
  int range(int lo, int hi) { return lo + static_cast<int>(u16() % static_cast<unsigned>(hi - lo + 1)); }

  /// A double near `center` (within ±scale) most of the time; sometimes a special value:
  /// NaN, ±inf, ±DBL_MAX, ±1e300, a denormal, ±0, an arbitrary bit pattern, a huge scale.
  double real(double center = 0.0, double scale = 1.0) {
    const std::uint8_t sel = byte();
    switch (sel) {
      case 0: return std::numeric_limits<double>::quiet_NaN();
      case 1: return std::numeric_limits<double>::infinity();
      case 2: return -std::numeric_limits<double>::infinity();
      case 3: return std::numeric_limits<double>::max();
      case 4: return -std::numeric_limits<double>::max();
      case 5: return 1e300;
      case 6: return std::numeric_limits<double>::denorm_min();
      case 7: return -0.0;
      case 8: return 0.0;
      case 9: {  // any bit pattern
        std::uint64_t b = 0;
        for (int k = 0; k < 8; ++k) b |= static_cast<std::uint64_t>(byte()) << (8 * k);
        double d;
        std::memcpy(&d, &b, sizeof d);
        return d;
      }
      case 10: return center + unit() * scale * 1e6;  // far out
      case 11: return center + unit() * scale * 1e-9;  // tiny perturbation
      case 12: return center;
      default: return center + unit() * scale;
    }
  }
  /// A value in [-1, 1).
  double unit() { return (static_cast<double>(u16()) - 32768.0) / 32768.0; }

 private:
  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t i_ = 0;
};

inline bool valid_status(gust::Status s) {
  return static_cast<unsigned>(s) <= static_cast<unsigned>(gust::Status::kInvalidConfig);
}

}  // namespace gust_fuzz
