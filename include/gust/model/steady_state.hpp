// Needs C++ exceptions (offline code: rotor-map calibration); #errors without them.
// Steady state of thrust-stand step tests for the rotor-map calibration
// (gust/model/rotor_calibration.hpp): the log is split where the command changes, the
// transient at the start of each constant-command segment is dropped, and the rest (the
// plateau) is averaged. Offline code: std::vector and exceptions are fine.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "gust/core/exceptions.hpp"
#include "gust/core/validate.hpp"
#include "gust/model/rotor_sample.hpp"

namespace gust {

/// How to find the steady state of a step test (RCbenchmark "steps" scripts hold each
/// command for ~1 s): split the log where the command changes, drop the transient at the
/// start of each constant-command segment, average the rest (the plateau).
struct SteadyStateOptions {
  double settle_time_s = 0.3;        ///< Dropped after each command change (logs with time).
  std::size_t settle_samples = 5;    ///< Dropped after each change when a sample has no time.
  std::size_t min_samples = 3;       ///< Plateaus with fewer settled samples are discarded.
  double command_tolerance = 1e-4;   ///< Commands closer than this are one step (0.1 µs of PWM).

  Validation validate() const {
    Validation v("steady_state");
    v.non_negative("settle_time_s", settle_time_s)
        .require(min_samples >= 1, "min_samples", "must be >= 1")
        .positive("command_tolerance", command_tolerance);
    return v;
  }
};

/// One constant-command segment of a step log and the average of its settled part.
struct Plateau {
  std::size_t segment_begin = 0;  ///< First sample of the constant-command segment.
  std::size_t segment_end = 0;    ///< One past its last sample.
  std::size_t begin = 0;          ///< First settled sample averaged.
  std::size_t end = 0;            ///< One past the last settled sample averaged.
  RotorSample mean;               ///< Average of samples [begin, end) (torque: of the finite ones).
  double thrust_std = 0.0;        ///< Sample standard deviation of the thrust on the plateau [N].
};

/// Splits `samples` (in log order) into constant-command segments, drops each segment's
/// transient and averages the rest. Segments too short to settle are skipped, so a ramp log
/// (command changing every sample) yields no plateau at all.
inline std::vector<Plateau> extract_steady_state(const std::vector<RotorSample>& samples,
                                                 const SteadyStateOptions& options = {}) {
  validated(options);
  std::vector<Plateau> plateaus;
  std::size_t seg = 0;
  while (seg < samples.size()) {
    std::size_t seg_end = seg + 1;
    while (seg_end < samples.size() &&
           std::abs(samples[seg_end].command - samples[seg].command) <= options.command_tolerance)
      ++seg_end;
    std::size_t begin = seg;
    const double t0 = samples[seg].time_s;
    if (std::isfinite(t0)) {
      while (begin < seg_end && !(samples[begin].time_s - t0 >= options.settle_time_s)) ++begin;
    } else {
      begin = std::min(seg_end, seg + options.settle_samples);
    }
    if (seg_end - begin >= options.min_samples && std::isfinite(samples[seg].command)) {
      Plateau p;
      p.segment_begin = seg;
      p.segment_end = seg_end;
      p.begin = begin;
      p.end = seg_end;
      const double n = static_cast<double>(seg_end - begin);
      double u = 0, v = 0, f = 0, t = 0, eta = 0;
      std::size_t n_eta = 0;
      for (std::size_t k = begin; k < seg_end; ++k) {
        u += samples[k].command;
        v += samples[k].voltage;
        f += samples[k].thrust_N;
        t += samples[k].time_s;
        if (std::isfinite(samples[k].torque_Nm)) {
          eta += samples[k].torque_Nm;
          ++n_eta;
        }
      }
      p.mean.command = u / n;
      p.mean.voltage = v / n;
      p.mean.thrust_N = f / n;
      p.mean.time_s = t / n;
      p.mean.torque_Nm =
          n_eta > 0 ? eta / static_cast<double>(n_eta) : std::numeric_limits<double>::quiet_NaN();
      double ss = 0;
      for (std::size_t k = begin; k < seg_end; ++k)
        ss += (samples[k].thrust_N - p.mean.thrust_N) * (samples[k].thrust_N - p.mean.thrust_N);
      p.thrust_std = n > 1 ? std::sqrt(ss / (n - 1)) : 0.0;
      if (std::isfinite(p.mean.voltage) && std::isfinite(p.mean.thrust_N)) plateaus.push_back(p);
    }
    seg = seg_end;
  }
  return plateaus;
}

}  // namespace gust
