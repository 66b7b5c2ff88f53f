// The body of the two front-end fuzz targets (fuzz_ekf_front_end.cpp, fuzz_ukf_front_end.cpp):
// the fuzz bytes are a sequence of operations on gust::DisturbanceEstimator<Filter, 4> (the
// 700 g preset) — steps with ESC commands + voltage, PWM, wrench or normalised thrust input,
// bursts of clean hover samples, reset — with arbitrary doubles in every field of the input and
// of the measurement, and arbitrary times (forwards, backwards, jumps, NaN). After every call the
// invariants below are checked.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "fuzz_input.hpp"
#include "gust/estimation/disturbance_estimator.hpp"
#include "gust/geometry/euler.hpp"
#include "gust/model/vehicle.hpp"

namespace gust_fuzz {

template <class Filter, bool kQuaternionAttitude>
struct EstimatorFuzz {
  using Est = gust::DisturbanceEstimator<Filter, 4>;
  using Meas = typename Est::Measurement;

  static const gust::VehicleParams<double, 4>& vehicle() {
    static const gust::VehicleParams<double, 4> v = gust::hummingbird_700g<double>();
    return v;
  }

  // A measurement near hover at the origin, every field perturbed or replaced by the bytes.
  static Meas measurement(Input& in) {
    Meas z;
    for (int i = 0; i < 3; ++i) z.p_W(i) = in.real(0.0, 2.0);
    for (int i = 0; i < 3; ++i) z.v_W(i) = in.real(0.0, 1.0);
    z.attitude_form = in.flag() ? gust::AttitudeForm::kQuaternion : gust::AttitudeForm::kEuler;
    for (int i = 0; i < 3; ++i) z.rpy(i) = in.real(0.0, 0.5);
    const std::uint8_t qsel = in.byte();
    if (qsel % 3 == 0) {  // raw coefficients (zero, non-unit, NaN, huge ...)
      z.q_W_B.coeffs() << in.real(0.0, 1.0), in.real(0.0, 1.0), in.real(0.0, 1.0), in.real(1.0, 1.0);
    } else {  // a unit quaternion from the angles (or NaN if they are)
      z.q_W_B = gust::quaternion_from_euler(z.rpy);
    }
    for (int i = 0; i < 3; ++i) z.omega_B(i) = in.real(0.0, 1.0);
    z.mask = in.flag() ? gust::dist_meas::kAll
                       : static_cast<gust::MeasurementMask>(in.u16() & gust::dist_meas::kAll);
    return z;
  }

  // A clean hover sample (to let the filter converge between garbage).
  static Meas hover_measurement() {
    Meas z;
    return z;
  }

  static double next_time(Input& in, double t) {
    const std::uint8_t sel = in.byte();
    switch (sel % 16) {
      case 0: return t - 0.01;                 // backwards
      case 1: return t;                        // repeated
      case 2: return t + 1e6;                  // a jump into the future
      case 3: return t - 1e6;                  // a jump into the past
      case 4: return in.real(t, 10.0);         // anything, near t
      case 5: return in.real(0.0, 1e9);        // anything at all
      case 6: return t + 0.6 + in.unit() * 0.5;  // around max_gap
      case 7: return t + std::ldexp(1.0, -40);   // a tiny step
      default: return t + 0.01 * (1.0 + 0.2 * in.unit());  // 100 Hz with jitter
    }
  }

  static void check(const Est& est, gust::Status s) {
    GUST_FUZZ_CHECK(valid_status(s));
    GUST_FUZZ_CHECK(static_cast<unsigned>(est.health()) <= static_cast<unsigned>(gust::EstimatorHealth::kFault));
    const auto w = est.estimate();
    GUST_FUZZ_CHECK(w.force_W.allFinite());
    GUST_FUZZ_CHECK(w.torque_B.allFinite());
    GUST_FUZZ_CHECK(w.force_cov.allFinite() && w.torque_cov.allFinite());
    for (int i = 0; i < 3; ++i) {
      GUST_FUZZ_CHECK(std::isfinite(std::sqrt(w.force_cov(i, i))));
      GUST_FUZZ_CHECK(std::isfinite(std::sqrt(w.torque_cov(i, i))));
    }
    const auto& P = est.filter().covariance();
    GUST_FUZZ_CHECK(P.allFinite());
    const double scale = P.cwiseAbs().maxCoeff();
    GUST_FUZZ_CHECK((P - P.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * scale);
    if (est.filter().initialized()) {
      Eigen::LLT<typename std::decay_t<decltype(P)>::PlainObject> llt(P);
      GUST_FUZZ_CHECK(llt.info() == Eigen::Success);
      GUST_FUZZ_CHECK(est.filter().state().allFinite());
      if constexpr (kQuaternionAttitude) {
        GUST_FUZZ_CHECK(std::abs(est.filter().attitude().norm() - 1.0) <= 1e-6);
      }
    }
  }

  static int run(const std::uint8_t* data, std::size_t size) {
    Input in(data, size);
    Est est(vehicle());
    if (!est.configured()) __builtin_trap();
    const double hover_cmd = 0.5;
    double t = in.real(0.0, 100.0);
    if (!std::isfinite(t)) t = 0.0;
    int ops = 0;
    while (!in.empty() && ops++ < 48) {
      const std::uint8_t op = in.byte();
      gust::Status s = gust::Status::kOk;
      switch (op % 8) {
        case 0: {  // (a) ESC commands + voltage
          t = next_time(in, t);
          typename Est::Commands u;
          for (int i = 0; i < 4; ++i) u(i) = in.real(hover_cmd, 0.5);
          const double v = in.real(11.1, 2.0);
          s = est.step(t, u, v, measurement(in));
          break;
        }
        case 1: {  // (a) PWM
          t = next_time(in, t);
          typename Est::Commands u;
          for (int i = 0; i < 4; ++i) u(i) = in.real(1500.0, 600.0);
          const double v = in.real(11.1, 2.0);
          s = est.step_pwm(t, u, v, measurement(in));
          break;
        }
        case 2: {  // (b) wrench
          t = next_time(in, t);
          gust::WrenchInput<double> u;
          u.thrust = in.real(vehicle().weight(), 5.0);
          for (int i = 0; i < 3; ++i) u.torque_B(i) = in.real(0.0, 0.1);
          u.torque_known = in.flag();
          s = est.step_wrench(t, u, measurement(in));
          break;
        }
        case 3: {  // (c) normalised thrust, torque known or not
          t = next_time(in, t);
          const double u = in.real(0.5, 0.5), hover = in.real(0.5, 0.5);
          gust::Vec3<double> tq;
          for (int i = 0; i < 3; ++i) tq(i) = in.real(0.0, 0.1);
          const bool known = in.flag();
          s = est.step_normalized(t, u, hover, measurement(in), known ? &tq : nullptr);
          break;
        }
        case 4:
          est.reset();
          s = est.last_status();
          break;
        case 5: {  // a burst of clean hover steps at 100 Hz
          const int n = in.range(1, 40);
          gust::WrenchInput<double> w;
          w.thrust = vehicle().weight();
          for (int k = 0; k < n; ++k) {
            t += 0.01;
            s = est.step_wrench(t, w, hover_measurement());
            check(est, s);
          }
          break;
        }
        case 6: {  // a step with a measurement only slightly off hover
          t = next_time(in, t);
          gust::WrenchInput<double> w;
          w.thrust = vehicle().weight();
          Meas z = hover_measurement();
          const int field = in.range(0, 12);
          const double x = in.real(0.0, 1.0);
          if (field < 3) z.p_W(field) = x;
          else if (field < 6) z.v_W(field - 3) = x;
          else if (field < 9) z.rpy(field - 6) = x;
          else if (field < 12) z.omega_B(field - 9) = x;
          else z.attitude_form = gust::AttitudeForm::kQuaternion, z.q_W_B.coeffs()(in.range(0, 3)) = x;
          s = est.step_wrench(t, w, z);
          break;
        }
        default: {  // time only: a clean sample at an arbitrary time
          t = in.real(t, 1e3);
          gust::WrenchInput<double> w;
          w.thrust = vehicle().weight();
          s = est.step_wrench(t, w, hover_measurement());
          if (!std::isfinite(t)) t = 0.0;
          break;
        }
      }
      check(est, s);
      if (!std::isfinite(t)) t = 0.0;
    }
    return 0;
  }
};

}  // namespace gust_fuzz
