// Umbrella header of gust's structured QP layer (gust::mpc): dims, problem, solution,
// options, KKT evaluation and the OcpQpSolver with its two Riccati-based algorithms.
#pragma once

#include "gust/mpc/qp/dims.hpp"
#include "gust/mpc/qp/kkt.hpp"
#include "gust/mpc/qp/options.hpp"
#include "gust/mpc/qp/problem.hpp"
#include "gust/mpc/qp/solution.hpp"
#include "gust/mpc/qp/solver.hpp"
