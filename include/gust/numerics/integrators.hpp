// Fixed-step explicit integrators for x' = f(x): forward Euler (the EKF's discretisation, paper
// §III-A) and classic 4th-order Runge–Kutta (the simulator's truth and the MPC's shooting).
// `f` is any callable `State f(const State&)`; State is a fixed-size Eigen vector, so nothing
// allocates. For states on a manifold, RK4 on the embedding followed by a projection
// (e.g. quaternion normalisation) is done by the caller-supplied `project`.
#pragma once

#include <Eigen/Core>

namespace gust {

/// x + dt f(x).
template <typename State, typename F>
State euler_step(const F& f, const State& x, typename State::Scalar dt) {
  return x + dt * f(x);
}

/// One RK4 step: x + dt/6 (k1 + 2 k2 + 2 k3 + k4).
template <typename State, typename F>
State rk4_step(const F& f, const State& x, typename State::Scalar dt) {
  using S = typename State::Scalar;
  const State k1 = f(x);
  const State k2 = f(State(x + (dt / S(2)) * k1));
  const State k3 = f(State(x + (dt / S(2)) * k2));
  const State k4 = f(State(x + dt * k3));
  return x + (dt / S(6)) * (k1 + S(2) * k2 + S(2) * k3 + k4);
}

/// RK4 with a projection back onto the manifold after the step (and of each stage argument,
/// which keeps a quaternion block unit-norm where f evaluates it).
template <typename State, typename F, typename Project>
State rk4_step(const F& f, const State& x, typename State::Scalar dt, const Project& project) {
  using S = typename State::Scalar;
  const State k1 = f(x);
  const State k2 = f(project(State(x + (dt / S(2)) * k1)));
  const State k3 = f(project(State(x + (dt / S(2)) * k2)));
  const State k4 = f(project(State(x + dt * k3)));
  return project(State(x + (dt / S(6)) * (k1 + S(2) * k2 + S(2) * k3 + k4)));
}

}  // namespace gust
