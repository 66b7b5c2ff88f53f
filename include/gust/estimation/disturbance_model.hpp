// What the paper's two disturbance filters (§III-A EKF, §III-B UKF) share, in one include: the
// state, input and measurement layouts (disturbance_layout.hpp), the tuning in vehicle-
// independent units (disturbance_config.hpp) and the measurement models
// (measurement_models.hpp).
#pragma once

#include "gust/estimation/disturbance_config.hpp"
#include "gust/estimation/disturbance_layout.hpp"
#include "gust/estimation/measurement_models.hpp"
