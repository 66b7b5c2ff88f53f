// One thrust-stand measurement of a single rotor: the input of the rotor-map calibration
// (gust/model/rotor_calibration.hpp) and the output of the thrust-stand CSV reader
// (gust/model/thrust_stand_csv.hpp). SI units; not a hot-path type.
#pragma once

#include <limits>

namespace gust {

struct RotorSample {
  double time_s = std::numeric_limits<double>::quiet_NaN();     ///< NaN when not logged.
  double command = std::numeric_limits<double>::quiet_NaN();    ///< Normalized ESC command u.
  double voltage = std::numeric_limits<double>::quiet_NaN();    ///< Battery voltage [V].
  double thrust_N = std::numeric_limits<double>::quiet_NaN();   ///< Thrust [N], positive up.
  double torque_Nm = std::numeric_limits<double>::quiet_NaN();  ///< Drag torque magnitude [N·m]; NaN when not measured.
};

}  // namespace gust
