// Needs C++ exceptions (offline code: thrust-stand CSV import); #errors without them.
// The units the thrust-stand reader (gust/model/thrust_stand_csv.hpp) accepts, as written in a
// header cell after folding (detail/thrust_stand_columns.hpp: lower case, µ → u, · and spaces
// dropped), and their factors to SI.
#pragma once

#include <string>

#include "gust/core/exceptions.hpp"
#include "gust/model/thrust_stand_log.hpp"

namespace gust {
namespace detail {

// Scale factors to SI for the supported units (µ and · already folded away).
inline bool thrust_scale(const std::string& unit, double& scale) {
  if (unit.empty() || unit == "n") scale = 1.0;
  else if (unit == "gf" || unit == "g") scale = 9.80665e-3;
  else if (unit == "kgf" || unit == "kg") scale = 9.80665;
  else if (unit == "lbf") scale = 4.4482216152605;
  else if (unit == "ozf") scale = 0.27801385095378125;
  else return false;
  return true;
}
inline bool torque_scale(const std::string& unit, double& scale) {
  if (unit.empty() || unit == "nm") scale = 1.0;
  else if (unit == "nmm") scale = 1e-3;
  else if (unit == "kgfm") scale = 9.80665;
  else if (unit == "lbfft") scale = 1.3558179483314004;
  else if (unit == "ozfin") scale = 7.0615518333333e-3;
  else return false;
  return true;
}

inline bool voltage_scale(const std::string& unit, double& scale) {
  if (unit.empty() || unit == "v") scale = 1.0;
  else if (unit == "mv") scale = 1e-3;
  else return false;
  return true;
}
inline bool time_scale(const std::string& unit, double& scale) {
  if (unit.empty() || unit == "s") scale = 1.0;
  else if (unit == "ms") scale = 1e-3;
  else return false;
  return true;
}
/// The command unit a header gives (`fallback` when it gives none).
inline bool command_unit_of(const std::string& unit, CommandUnit fallback, CommandUnit& out) {
  if (unit.empty()) out = fallback;
  else if (unit == "us") out = CommandUnit::kPwmMicroseconds;
  else if (unit == "%") out = CommandUnit::kPercent;
  else return false;
  return true;
}

}  // namespace detail
}  // namespace gust
