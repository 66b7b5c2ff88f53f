// Needs C++ exceptions (offline code: thrust-stand CSV import); #errors without them.
// Whether a quantity that must grow with the command (thrust, drag torque) was logged
// negated, decided from the data by the thrust-stand reader (gust/model/thrust_stand_csv.hpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <string>
#include <vector>

#include "gust/core/exceptions.hpp"

namespace gust {
namespace detail {

// Decides whether a quantity that must grow with the command was logged negated: compares
// the mean of the top and bottom quarters of the samples by command; the trend counts only
// when it exceeds 3 standard errors.
inline bool detect_negated(const std::vector<double>& command, const std::vector<double>& value,
                           const char* what, std::string& note) {
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < value.size(); ++i)
    if (std::isfinite(value[i])) idx.push_back(i);
  std::ostringstream os;
  if (idx.size() < 8) {
    os << "kept as logged (too few samples to detect a trend)";
    note = os.str();
    return false;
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
  if (diff < -3.0 * se) {
    os << ": falls with the command, so it was logged negative; negated";
    note = os.str();
    return true;
  }
  if (diff > 3.0 * se)
    os << ": grows with the command; kept as logged";
  else
    os << ": no clear trend (within 3 standard errors); kept as logged";
  note = os.str();
  return false;
}

}  // namespace detail
}  // namespace gust
