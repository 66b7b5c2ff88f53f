// Needs C++ exceptions (offline code); #errors without them. Umbrella header of gust's offline
// tools on top of the run-time API: thrust-stand CSV import, rotor-map calibration and rotor-map
// files. They run on a desk, not in flight, and report bad input by throwing.
#pragma once

#include "gust/core/exceptions.hpp"
#include "gust/gust.hpp"
#include "gust/model/rotor_calibration.hpp"
#include "gust/model/rotor_map_io.hpp"
#include "gust/model/thrust_stand_csv.hpp"
