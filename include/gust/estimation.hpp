// All of gust/estimation: the generic Ekf<Model> / Ukf<Model>, the paper's disturbance EKF and
// UKF (§III) with their tuning presets, and the autopilot front end that feeds them.
#pragma once

#include "gust/estimation/disturbance_config.hpp"
#include "gust/estimation/disturbance_ekf.hpp"
#include "gust/estimation/disturbance_estimator.hpp"
#include "gust/estimation/disturbance_layout.hpp"
#include "gust/estimation/disturbance_ukf.hpp"
#include "gust/estimation/ekf.hpp"
#include "gust/estimation/estimator_health.hpp"
#include "gust/estimation/filter_model.hpp"
#include "gust/estimation/measurement_models.hpp"
#include "gust/estimation/tuning.hpp"
#include "gust/estimation/ukf.hpp"
