// Needs C++ exceptions (offline code: simulator); #errors without them.
// The recent (t, ESC commands, voltage) an estimator adapter was given, so that a state-estimator
// output valid at z.t = t − latency is paired with the input that was being applied at z.t
// (what a companion computer does with time-stamped actuator outputs). Used by
// sim::FilterEstimator and by any reference estimator that must see the same alignment.
#pragma once

#include <array>
#include <cstddef>

#include <Eigen/Core>

#include "gust/core/exceptions.hpp"

namespace gust::sim {

template <int N>
class InputHistory {
 public:
  using Commands = Eigen::Matrix<double, N, 1>;
  struct Sample {
    double t = 0.0;
    Commands commands = Commands::Zero();
    double voltage = 0.0;
  };
  static constexpr int kSize = 64;

  void clear() noexcept { count_ = 0; }
  void push(double t, const Commands& commands, double voltage) noexcept {
    samples_[count_ % kSize] = {t, commands, voltage};
    ++count_;
  }
  /// The newest recorded input at or before time t (the oldest kept if none). Call after push().
  const Sample& at(double t) const noexcept {
    const long newest = static_cast<long>(count_) - 1;
    const long oldest = count_ > kSize ? static_cast<long>(count_ - kSize) : 0;
    for (long k = newest; k > oldest; --k)
      if (samples_[static_cast<std::size_t>(k % kSize)].t <= t + 1e-9) return samples_[static_cast<std::size_t>(k % kSize)];
    return samples_[static_cast<std::size_t>(oldest % kSize)];
  }

 private:
  std::array<Sample, kSize> samples_{};
  std::size_t count_ = 0;
};

}  // namespace gust::sim
