// Needs C++ exceptions (offline code: simulator); #errors without them.
// System identification of gust's simulated attitude loop, for the MPC's prediction model
// (mpc/model.hpp: φ̇ = (k_φ φ_ref − φ)/τ_φ, the same for θ; Kamel et al. 2017 identify theirs
// the same way on the real vehicle). The step test: the vehicle hovers at the hover thrust,
// the attitude controller (sim/attitude_controller.hpp) receives a roll (or pitch) reference
// step of `step` rad at t = t_step with the thrust raised to m g / cos(step) so that the
// altitude holds; the truth angle is recorded at the truth rate. The gain is the mean angle
// over the last `settle_window` seconds divided by the step; τ is the least-squares fit of
// the first-order response k·step·(1 − exp(−t/τ)) to the recorded angle (a golden-section
// search over τ: the cost is unimodal in τ for a first-order fit). No delay term: the MPC's
// model has none, so the fitted τ absorbs the loop's dead time and motor lag.
// docs/mpc.md, "Attitude model", gives the figures; tests/sim/test_attitude_identification.cpp
// checks that mpc::ModelParams' defaults match this test.
#pragma once

#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "gust/core/exceptions.hpp"
#include "gust/geometry/euler.hpp"
#include "gust/sim/attitude_controller.hpp"
#include "gust/sim/simulator.hpp"

namespace gust::sim {

struct AttitudeStepTest {
  int axis = 0;                 ///< 0 roll, 1 pitch
  double step = 0.15;           ///< reference step [rad]
  double t_step = 0.5;          ///< [s]
  double duration = 2.5;        ///< [s]
  double settle_window = 0.5;   ///< the gain is measured over the last this many seconds [s]
};

struct FirstOrderFit {
  double gain = NAN;  ///< k: steady angle / reference
  double tau = NAN;   ///< τ [s]
  double rms = NAN;   ///< RMS residual of the fit [rad]
};

/// Runs the step test on the simulator's vehicle and attitude loop (no disturbances).
template <int N = 4>
FirstOrderFit identify_attitude_step(const typename Simulator<N>::Params& sim_params,
                                     const AttitudeControllerParams& att_params, const AttitudeStepTest& test = {}) {
  Simulator<N> sim(sim_params);
  RigidBodyState<double> s0;
  s0.p_W = Eigen::Vector3d(0, 0, 1.5);
  sim.reset(s0, 1);
  AttitudeController<N> att(sim_params.vehicle, att_params);
  const long div = std::lround(sim_params.truth_rate_hz / att_params.rate_hz);
  const long steps = std::lround(test.duration * sim_params.truth_rate_hz);
  std::vector<double> t_log, y_log;
  typename AttitudeController<N>::Commands u;
  for (long k = 0; k <= steps; ++k) {
    const double t = k * sim.dt();
    const bool on = t >= test.t_step;
    Eigen::Vector3d rpy = Eigen::Vector3d::Zero();
    if (on) rpy(test.axis) = test.step;
    const double thrust = sim_params.vehicle.weight() / (on ? std::cos(test.step) : 1.0);
    if (k % div == 0) {
      att.update(sim.truth().state.q_W_B, sim.truth().state.omega_B, thrust, rpy, sim.truth().voltage, &u);
      sim.set_commands(u);
    }
    if (on) {
      t_log.push_back(t - test.t_step);
      y_log.push_back(euler_from_quaternion(sim.truth().state.q_W_B)(test.axis));
    }
    sim.step();
  }
  FirstOrderFit fit;
  double sum = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < t_log.size(); ++i)
    if (t_log[i] >= t_log.back() - test.settle_window) sum += y_log[i], ++n;
  fit.gain = sum / n / test.step;
  const auto cost = [&](double tau) {
    double c = 0.0;
    for (std::size_t i = 0; i < t_log.size(); ++i) {
      const double e = y_log[i] - fit.gain * test.step * (1.0 - std::exp(-t_log[i] / tau));
      c += e * e;
    }
    return c;
  };
  double a = 0.01, b = 1.0;  // golden-section search for τ
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - g * (b - a), d = a + g * (b - a);
  for (int it = 0; it < 60; ++it) {
    if (cost(c) < cost(d)) b = d; else a = c;
    c = b - g * (b - a);
    d = a + g * (b - a);
  }
  fit.tau = 0.5 * (a + b);
  fit.rms = std::sqrt(cost(fit.tau) / static_cast<double>(t_log.size()));
  return fit;
}

}  // namespace gust::sim
