// The "simple filter" of issue 11 ("Must show" 2): a linear Kalman filter per world axis with
// state x = [v_i, a_i] (velocity and external acceleration a = f_ext / m), as a scenario-runner
// EstimatorAdapter, so it is fed exactly what gust's FilterEstimator is fed.
//
// Model, per world axis i, between two state-estimator outputs (zero-order hold of the input):
//   v̇_i = (R_W_B e_z T / m + g)_i + a_i + w_v,    ȧ_i = w_a,
// Inputs: the collective thrust T from the mixer's forward map (the vehicle's rotor maps) of the
// ESC commands applied at the measurement's time and the measured battery voltage — the same
// commands and the same map gust's front end uses — the measured attitude R_W_B and the mass.
// Measurement: the velocity only. Position is not fused: the issue defines the reference as a
// velocity + force state per axis, and a position state would make it a different, third-order
// filter; velocity is also what carries the force information (a = dv/dt − thrust − g), whereas
// the position only adds its integral. The reference is therefore a plain "differentiate the
// velocity against the thrust" filter, the kind a user writes in an afternoon.
//
// Noise, from the same physical densities gust's defaults use (not tuned against gust):
//   w_v: white, density sigma_vel [m/s/√s]  (DisturbanceFilterConfig::sigma_vel, thrust-map error),
//   w_a: white, density force_accel_density [m/s²/√s]  (the preset's force random walk / m),
//   R  = meas_sigma_vel² (the preset's velocity σ for the sensor grade),
//   initial σ of a: init_force_weight · g (the same fraction of the weight gust starts from).
// The continuous-time noise is discretised exactly for the constant-velocity pair:
//   Q = [[q_v dt + q_a dt³/3, q_a dt²/2], [q_a dt²/2, q_a dt]].
#pragma once

#include <array>
#include <cstddef>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/estimation/disturbance_config.hpp"
#include "gust/model/mixer.hpp"
#include "gust/sim/input_history.hpp"
#include "gust/sim/scenario.hpp"

namespace gust_test {

template <int N = 4>
class AxisKf final : public gust::sim::EstimatorAdapter<N> {
 public:
  using Commands = Eigen::Matrix<double, N, 1>;

  /// `tuning`: the preset gust's filters get (tuning_for(sensor)); only its physical densities
  /// and the velocity σ are read.
  AxisKf(const gust::VehicleParams<double, N>& vehicle, const gust::DisturbanceFilterConfig<double>& tuning)
      : mixer_(vehicle),
        mass_(vehicle.mass),
        q_v_(tuning.sigma_vel * tuning.sigma_vel),
        q_a_(tuning.force_accel_density * tuning.force_accel_density),
        r_v_(tuning.meas_sigma_vel.cwiseAbs2()),
        p_a0_(tuning.init_force_weight * gust::kGravity * tuning.init_force_weight * gust::kGravity) {}

  const char* name() const noexcept override { return "axis_kf"; }
  void reset() override {
    initialized_ = false;
    history_.clear();
    last_z_t_ = -1e300;
  }

  gust::Status update(double t, const gust::sim::StateMeasurement& z, const Commands& esc, double voltage) override {
    history_.push(t, esc, voltage);
    if (!(z.t > last_z_t_)) return gust::Status::kOk;  // no new sample: nothing to fuse
    const auto& in = history_.at(z.t);
    if (initialized_) {
      const double dt = z.t - t_;
      const double dt2 = dt * dt;
      for (int i = 0; i < 3; ++i) {
        Eigen::Vector2d& x = x_[i];
        Eigen::Matrix2d& P = P_[i];
        // Predict with the input held since the previous sample.
        x(0) += dt * (thrust_acc_W_(i) + x(1));
        Eigen::Matrix2d F;
        F << 1.0, dt, 0.0, 1.0;
        Eigen::Matrix2d Q;
        Q << q_v_ * dt + q_a_ * dt2 * dt / 3.0, q_a_ * dt2 / 2.0, q_a_ * dt2 / 2.0, q_a_ * dt;
        P = F * P * F.transpose() + Q;
        // Update with the measured velocity (scalar; Joseph form).
        const double s = P(0, 0) + r_v_(i);
        const Eigen::Vector2d K = P.col(0) / s;
        x += K * (z.state.v_W(i) - x(0));
        Eigen::Matrix2d IKH = Eigen::Matrix2d::Identity();
        IKH.col(0) -= K;
        P = IKH * P * IKH.transpose() + r_v_(i) * K * K.transpose();
      }
    } else {
      for (int i = 0; i < 3; ++i) {
        x_[i] << z.state.v_W(i), 0.0;
        P_[i] << r_v_(i), 0.0, 0.0, p_a0_;
      }
      initialized_ = true;
    }
    t_ = z.t;
    last_z_t_ = z.t;
    take_input(in, z);
    return gust::Status::kOk;
  }

  gust::WrenchEstimate<double> estimate() const override {
    gust::WrenchEstimate<double> w;
    w.valid = initialized_;
    for (int i = 0; i < 3; ++i) {
      w.force_W(i) = mass_ * x_[i](1);
      w.force_cov(i, i) = mass_ * mass_ * P_[i](1, 1);
    }
    return w;
  }

 private:

  void take_input(const typename gust::sim::InputHistory<N>::Sample& in, const gust::sim::StateMeasurement& z) {
    typename gust::Mixer<double, N>::Mix mix;
    mixer_.mix(in.commands, in.voltage, mix);
    thrust_acc_W_ = z.state.q_W_B * Eigen::Vector3d(0.0, 0.0, mix.wrench(0) / mass_) + gust::gravity_W<double>();
  }

  gust::Mixer<double, N> mixer_;
  double mass_, q_v_, q_a_;
  Eigen::Vector3d r_v_;
  double p_a0_;
  bool initialized_ = false;
  double t_ = 0.0, last_z_t_ = -1e300;
  gust::sim::InputHistory<N> history_;
  std::array<Eigen::Vector2d, 3> x_{};
  std::array<Eigen::Matrix2d, 3> P_{};
  Eigen::Vector3d thrust_acc_W_ = Eigen::Vector3d::Zero();
};

}  // namespace gust_test
