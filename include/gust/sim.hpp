// Needs C++ exceptions (offline code: simulator); #errors without them. Umbrella header of
// gust's simulator (gust::sim): truth dynamics, motors, battery, attitude controller,
// disturbances, sensors, the scenario runner and the paper's scenarios. The library itself never
// includes it.
#pragma once

#include "gust/sim/aerodynamics.hpp"
#include "gust/sim/attitude_controller.hpp"
#include "gust/sim/battery.hpp"
#include "gust/sim/disturbance.hpp"
#include "gust/sim/filter_estimator.hpp"
#include "gust/sim/ground_effect.hpp"
#include "gust/sim/metrics.hpp"
#include "gust/sim/random.hpp"
#include "gust/sim/scenario.hpp"
#include "gust/sim/scenarios.hpp"
#include "gust/sim/sensors.hpp"
#include "gust/sim/simulator.hpp"
#include "gust/sim/wind.hpp"
