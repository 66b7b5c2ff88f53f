// All of gust/estimation: the generic Ekf<Model> / Ukf<Model>, the paper's disturbance EKF and
// UKF (§III), and the autopilot front end that feeds them ESC commands and measured states.
#pragma once

#include "gust/estimation/disturbance_ekf.hpp"
#include "gust/estimation/disturbance_estimator.hpp"
#include "gust/estimation/disturbance_model.hpp"
#include "gust/estimation/disturbance_ukf.hpp"
#include "gust/estimation/ekf.hpp"
#include "gust/estimation/filter_model.hpp"
#include "gust/estimation/ukf.hpp"
