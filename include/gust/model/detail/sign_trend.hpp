// Needs C++ exceptions (offline code: thrust-stand CSV import); #errors without them.
// Whether a quantity that must grow with the command (thrust, drag torque) does, judged from
// the data by the thrust-stand reader (gust/model/thrust_stand_csv.hpp): a torque that falls
// was logged with the other spin sign, a thrust that falls is refused.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "gust/core/exceptions.hpp"

namespace gust {
namespace detail {

enum class Trend : std::uint8_t { kGrows, kFalls, kUnclear, kTooFewSamples };

// The trend of `value` with the command: the mean of the top quarter of the samples by command
// against the bottom quarter; it counts only beyond 3 standard errors. `note` gets the numbers.
inline Trend trend_with_command(const std::vector<double>& command, const std::vector<double>& value,
                                const char* what, std::string& note) {
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < value.size(); ++i)
    if (std::isfinite(value[i])) idx.push_back(i);
  std::ostringstream os;
  if (idx.size() < 8) {
    note = "too few samples to detect a trend";
    return Trend::kTooFewSamples;
  }
  std::stable_sort(idx.begin(), idx.end(),
                   [&](std::size_t x, std::size_t y) { return command[x] < command[y]; });
  const std::size_t q = idx.size() / 4;
  auto stats = [&](std::size_t from, std::size_t to, double& mean, double& var) {
    mean = 0;
    for (std::size_t k = from; k < to; ++k) mean += value[idx[k]];
    mean /= static_cast<double>(to - from);
    var = 0;
    for (std::size_t k = from; k < to; ++k) var += (value[idx[k]] - mean) * (value[idx[k]] - mean);
    var /= static_cast<double>(std::max<std::size_t>(to - from - 1, 1));
  };
  double m_lo, v_lo, m_hi, v_hi;
  stats(0, q, m_lo, v_lo);
  stats(idx.size() - q, idx.size(), m_hi, v_hi);
  const double diff = m_hi - m_lo;
  const double se = std::sqrt(v_lo / static_cast<double>(q) + v_hi / static_cast<double>(q));
  os << what << " mean " << m_hi << " over the top quarter of commands vs " << m_lo
     << " over the bottom quarter";
  note = os.str();
  if (diff < -3.0 * se) return Trend::kFalls;
  if (diff > 3.0 * se) return Trend::kGrows;
  return Trend::kUnclear;
}

// The torque's sign follows the spin direction, so a torque that falls with the command was
// logged negative: returns true (negate) and completes `note`.
inline bool detect_negated(const std::vector<double>& command, const std::vector<double>& value,
                           const char* what, std::string& note) {
  switch (trend_with_command(command, value, what, note)) {
    case Trend::kFalls: note += ": falls with the command, so it was logged negative; negated"; return true;
    case Trend::kGrows: note += ": grows with the command; kept as logged"; return false;
    case Trend::kTooFewSamples: note = "kept as logged (" + note + ")"; return false;
    case Trend::kUnclear: break;
  }
  note += ": no clear trend (within 3 standard errors); kept as logged";
  return false;
}

}  // namespace detail
}  // namespace gust
