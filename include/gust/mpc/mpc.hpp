// Umbrella header of gust's nonlinear MPC (gust::mpc, paper §IV-D): model and shooting,
// OCP data and options, the SQP on the structured QP, and the MpcController.
#pragma once

#include "gust/mpc/config.hpp"
#include "gust/mpc/cost.hpp"
#include "gust/mpc/model.hpp"
#include "gust/mpc/mpc_controller.hpp"
#include "gust/mpc/ocp.hpp"
#include "gust/mpc/options.hpp"
#include "gust/mpc/qp/qp.hpp"
#include "gust/mpc/sqp.hpp"
