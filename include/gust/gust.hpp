// Umbrella header of gust's run-time API, everything a flight stack calls: core, geometry,
// numerics, the vehicle models and mixer, the disturbance estimators, guidance and PID, and the
// MPC. It builds with -fno-exceptions -fno-rtti. The offline code (thrust-stand import,
// calibration, rotor-map files) is in gust/offline.hpp, the simulator in gust/sim.hpp; both
// need exceptions. Prefer the stage headers in larger projects.
#pragma once

#include "gust/core/assert.hpp"
#include "gust/core/index.hpp"
#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/geometry.hpp"
#include "gust/numerics.hpp"
#include "gust/model/autopilot_frames.hpp"
#include "gust/model/mass_properties.hpp"
#include "gust/model/mixer.hpp"
#include "gust/model/rigid_body.hpp"
#include "gust/model/rotor_map.hpp"
#include "gust/model/vehicle.hpp"
#include "gust/model/wrench_estimate.hpp"
#include "gust/estimation.hpp"
#include "gust/control.hpp"
#include "gust/mpc/mpc.hpp"
