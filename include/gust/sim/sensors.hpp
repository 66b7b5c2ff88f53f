// Needs C++ exceptions (offline code: simulator); #errors without them.
// Models of the onboard state estimator's output — what gust's disturbance filters receive as
// z = [p v attitude ω] (paper §III-A): "mocap" (indoor motion capture fused by the autopilot),
// "gps" (outdoor GPS + IMU, attitude from IMU only) and "perfect". Each has its own rate and
// latency and adds white noise plus first-order Gauss–Markov (slowly drifting) errors; the
// attitude error is a body-frame rotation q ⊗ exp(δ). Values and their sources are in
// docs/simulator.md.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/core/exceptions.hpp"
#include "gust/core/validate.hpp"
#include "gust/estimation/tuning.hpp"
#include "gust/geometry/so3.hpp"
#include "gust/model/rigid_body.hpp"
#include "gust/sim/random.hpp"

namespace gust::sim {

/// One output of the state estimator; `t` is the time the data are valid for.
struct StateMeasurement {
  double t = 0.0;
  RigidBodyState<double> state;
};

struct StateSensorParams {
  SensorGrade grade = SensorGrade::kMocap;  ///< which tuning preset matches this sensor
  double rate_hz = 100.0;
  double latency_s = 0.0;
  double pos_white = 0.0, pos_drift = 0.0, pos_drift_tau = 30.0;        ///< [m], [m], [s]
  double vel_white = 0.0, vel_drift = 0.0, vel_drift_tau = 2.0;         ///< [m/s], [m/s], [s]
  double att_white = 0.0, att_drift = 0.0, att_drift_tau = 5.0;         ///< [rad], [rad], [s]
  double gyro_white = 0.0, gyro_bias = 0.0, gyro_bias_tau = 300.0;      ///< [rad/s], [rad/s], [s]

  /// Indoor motion capture (Vicon) fused by the autopilot's EKF.
  static StateSensorParams mocap() {
    StateSensorParams p;
    p.rate_hz = 100.0;
    p.latency_s = 0.010;
    p.pos_white = 0.001;                       // ≈ 1 mm
    p.vel_white = 0.01;                        // mocap + IMU fused velocity
    p.att_white = 0.1 * M_PI / 180.0;          // ≈ 0.1°
    p.gyro_white = 0.003;                      // filtered gyro, "clean rates"
    p.gyro_bias = 0.001;
    return p;
  }
  /// Outdoor GPS (u-blox M8-class) + IMU; attitude from the IMU alone.
  static StateSensorParams gps() {
    StateSensorParams p;
    p.grade = SensorGrade::kGpsIns;
    p.rate_hz = 100.0;
    p.latency_s = 0.010;
    p.pos_white = 0.05;
    p.pos_drift = 0.30;                        // decimetre-level, slowly wandering
    p.pos_drift_tau = 30.0;
    p.vel_white = 0.03;
    p.vel_drift = 0.06;                        // ≈ 0.05–0.1 m/s in total
    p.vel_drift_tau = 2.0;
    p.att_white = 0.2 * M_PI / 180.0;
    p.att_drift = 1.0 * M_PI / 180.0;          // ≈ 1° from IMU-only attitude
    p.att_drift_tau = 5.0;
    p.gyro_white = 0.01;
    p.gyro_bias = 0.005;
    return p;
  }
  static StateSensorParams perfect() { return StateSensorParams{}; }

  Validation validate() const {
    Validation v("state_sensor");
    v.positive("rate_hz", rate_hz).non_negative("latency_s", latency_s);
    v.non_negative("pos_white", pos_white).non_negative("pos_drift", pos_drift).positive("pos_drift_tau", pos_drift_tau);
    v.non_negative("vel_white", vel_white).non_negative("vel_drift", vel_drift).positive("vel_drift_tau", vel_drift_tau);
    v.non_negative("att_white", att_white).non_negative("att_drift", att_drift).positive("att_drift_tau", att_drift_tau);
    v.non_negative("gyro_white", gyro_white).non_negative("gyro_bias", gyro_bias).positive("gyro_bias_tau", gyro_bias_tau);
    return v;
  }
};

/// Keeps a short history of truth (to apply latency) and produces noisy outputs on demand.
class StateSensor {
 public:
  static constexpr int kHistory = 1024;  ///< truth samples kept (≥ 1 s at 1 kHz)

  explicit StateSensor(const StateSensorParams& p = StateSensorParams::mocap()) : p_(validated(p)) { reset(1); }

  const StateSensorParams& params() const noexcept { return p_; }

  void reset(std::uint64_t seed) {
    rng_ = Random::stream(seed, 0x5E45ull);
    count_ = 0;
    pos_d_.setZero();
    vel_d_.setZero();
    att_d_.setZero();
    // Drifts start from their stationary distribution; the bias is a random constant + GM.
    for (int i = 0; i < 3; ++i) {
      pos_d_(i) = p_.pos_drift * rng_.normal();
      vel_d_(i) = p_.vel_drift * rng_.normal();
      att_d_(i) = p_.att_drift * rng_.normal();
      bias_(i) = p_.gyro_bias * rng_.normal();
    }
    last_t_ = 0.0;
  }

  /// Records the truth at time t (call once per truth step, in order).
  void record(double t, const RigidBodyState<double>& truth) {
    history_[count_ % kHistory] = {t, truth};
    ++count_;
  }

  /// The estimator output available at t_now: truth at t_now − latency plus noise.
  StateMeasurement measure(double t_now) {
    const StateMeasurement& tr = delayed(t_now - p_.latency_s);
    const double dt = tr.t - last_t_ > 0.0 ? tr.t - last_t_ : 1.0 / p_.rate_hz;
    last_t_ = tr.t;
    gauss_markov(pos_d_, p_.pos_drift, p_.pos_drift_tau, dt);
    gauss_markov(vel_d_, p_.vel_drift, p_.vel_drift_tau, dt);
    gauss_markov(att_d_, p_.att_drift, p_.att_drift_tau, dt);
    gauss_markov(bias_, p_.gyro_bias, p_.gyro_bias_tau, dt);
    StateMeasurement m;
    m.t = tr.t;
    m.state.p_W = tr.state.p_W + pos_d_ + white(p_.pos_white);
    m.state.v_W = tr.state.v_W + vel_d_ + white(p_.vel_white);
    m.state.q_W_B = (tr.state.q_W_B * quaternion_exp(Eigen::Vector3d(att_d_ + white(p_.att_white)))).normalized();
    m.state.omega_B = tr.state.omega_B + bias_ + white(p_.gyro_white);
    return m;
  }

 private:
  const StateMeasurement& delayed(double t) const {
    // Newest sample with time ≤ t (or the oldest kept).
    const long newest = static_cast<long>(count_) - 1;
    const long oldest = count_ > kHistory ? static_cast<long>(count_ - kHistory) : 0;
    for (long k = newest; k > oldest; --k)
      if (history_[k % kHistory].t <= t + 1e-12) return history_[k % kHistory];
    return history_[oldest % kHistory];
  }
  Eigen::Vector3d white(double sigma) {
    if (sigma <= 0.0) return Eigen::Vector3d::Zero();
    return Eigen::Vector3d(sigma * rng_.normal(), sigma * rng_.normal(), sigma * rng_.normal());
  }
  void gauss_markov(Eigen::Vector3d& x, double sigma, double tau, double dt) {
    if (sigma <= 0.0) return;
    const double a = std::exp(-dt / tau);
    const double b = sigma * std::sqrt(1.0 - a * a);
    for (int i = 0; i < 3; ++i) x(i) = a * x(i) + b * rng_.normal();
  }

  StateSensorParams p_;
  std::array<StateMeasurement, kHistory> history_{};
  std::size_t count_ = 0;
  Eigen::Vector3d pos_d_, vel_d_, att_d_, bias_ = Eigen::Vector3d::Zero();
  double last_t_ = 0.0;
  Random rng_{1};
};

}  // namespace gust::sim
