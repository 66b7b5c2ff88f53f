// Issue 15 "Build" 2 and 3: fault scenarios in the simulator, each with its expected behaviour
// (docs/robustness.md lists them with the measured outcome), and the one-hour soak.
//
// Every fault flies the 0.7 kg preset at 1.5 m hover with mocap-grade state estimation, the EKF
// through its front end (gust::sim::EkfEstimator) and the PID (or, for the QP fault, the MPC),
// a few simulated seconds each. The checks are on measured quantities with margins: no NaN
// anywhere in the trace, position error bounds, the status and health the library reports, and
// recovery within a time. The faults:
//   - motors saturating (a 90° yaw step asks for far more yaw torque than the rotors give);
//   - one rotor losing 30 % of its thrust mid-flight (Simulator::Params::rotor_fault);
//   - a 0.5 s dropout of the state-estimator output (Scenario::sensor_fault drops samples);
//   - a 20 cm mocap glitch for one sample (Scenario::sensor_fault moves one sample);
//   - the estimator's clock jumping +1000 s (a wrapper adds the offset to its timestamps);
//   - the battery sagging to cut-off (a nearly empty, 20 mAh pack: minutes of discharge in s);
//   - the estimator given a 20 % heavier mass than the vehicle's;
//   - the MPC's QP failing on purpose (MpcController::set_sqp_options with a QP that cannot
//     finish, for 2.3 s).
// The soak ([.soak], CTest label "soak", outside the default run): one simulated hour of random
// gusts and random waypoints with EKF + MPC and with EKF + PID; checks no NaN, the filter
// covariance finite, symmetric and positive definite with a bounded trace, and the per-call
// time of the estimator and the controller in 10 % chunks (drift: last chunk / first chunk).
// GUST_SOAK_SECONDS overrides the duration (for a quick look).
//
// tests/sim is one unity translation unit: everything here, the test cases included, lives in
// namespace gust_faults.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>

#include "gust/control/pid.hpp"
#include "gust/mpc/mpc_controller.hpp"
#include "gust/sim/filter_estimator.hpp"
#include "gust/sim/random.hpp"
#include "gust/sim/scenarios.hpp"

namespace gust_faults {

using Scenario = gust::sim::Scenario<4>;
using Run = gust::sim::RunResult<4>;
using gust::EstimatorHealth;
using gust::Status;

constexpr double kHoverZ = gust::sim::scenario_geometry::kHoverHeight;

/// One call of the estimator as the front end reported it.
struct EstimatorCall {
  double t = 0.0;  ///< simulation time (not the possibly faulty timestamp)
  Status status = Status::kOk;
  EstimatorHealth health = EstimatorHealth::kUninitialized;
  std::uint32_t reasons = 0;
  bool valid = false;
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
};

/// The EKF adapter, recording the front end's health at every call; from t_jump on it adds
/// `clock_offset` to every timestamp it passes on (the estimator's clock jumped).
class Probe final : public gust::sim::EstimatorAdapter<4> {
 public:
  Probe(const gust::VehicleParams<double, 4>& vehicle, const gust::sim::StateSensorParams& sensor,
        double t_jump = 1e300, double clock_offset = 0.0)
      : ekf_("ekf", vehicle, gust::sim::tuning_for(sensor)), t_jump_(t_jump), offset_(clock_offset) {
    calls.reserve(4096);
  }
  const char* name() const noexcept override { return "ekf+probe"; }
  void attach(const gust::sim::Simulator<4>* sim) override { ekf_.attach(sim); }
  void reset() override {
    ekf_.reset();
    calls.clear();
  }
  Status update(double t, const gust::sim::StateMeasurement& z, const Eigen::Matrix<double, 4, 1>& u,
                double voltage) override {
    Status s;
    if (t >= t_jump_) {
      gust::sim::StateMeasurement zj = z;
      zj.t += offset_;
      s = ekf_.update(t + offset_, zj, u, voltage);
    } else {
      s = ekf_.update(t, z, u, voltage);
    }
    const auto& fe = ekf_.front_end();
    const auto w = ekf_.estimate();
    calls.push_back({t, s, fe.health(), fe.health_reasons(), w.valid, w.force_W});
    return s;
  }
  gust::WrenchEstimate<double> estimate() const override { return ekf_.estimate(); }
  const gust::sim::EkfEstimator& ekf() const { return ekf_; }

  std::vector<EstimatorCall> calls;

 private:
  gust::sim::EkfEstimator ekf_;
  double t_jump_, offset_;
};

/// Hover at 1.5 m for `duration` s, mocap grade.
inline Scenario hover(double duration) { return gust::sim::hover_scenario(duration); }

inline Run fly_pid(const Scenario& s, gust::sim::EstimatorAdapter<4>* est, bool feedforward = true) {
  gust::PidPositionController<double>::Config c;
  c.disturbance_feedforward = feedforward;
  gust::PidPositionController<double> pid(c);
  return gust::sim::run_scenario<4>(s, pid, est);
}

/// Everything in the trace is finite: truth, measurement, setpoint, commands, estimate.
inline bool trace_finite(const Run& r) {
  for (const auto& row : r.trace) {
    if (!row.truth.p_W.allFinite() || !row.truth.v_W.allFinite() || !row.truth.q_W_B.coeffs().allFinite() ||
        !row.truth.omega_B.allFinite() || !row.measured.p_W.allFinite() || !std::isfinite(row.setpoint.thrust) ||
        !row.setpoint.q_W_B.coeffs().allFinite() || !row.commands.allFinite() || !row.estimate.force_W.allFinite() ||
        !row.estimate.torque_B.allFinite() || !row.estimate.force_cov.allFinite())
      return false;
  }
  return true;
}

/// Largest ‖p_true − p_ref‖ over t ∈ [t0, t1).
inline double max_error(const Run& r, double t0, double t1 = 1e300) {
  double e = 0.0;
  for (const auto& row : r.trace)
    if (row.t >= t0 && row.t < t1) e = std::max(e, (row.truth.p_W - row.reference.p_W).norm());
  return e;
}

/// First time ≥ t0 after which ‖p_true − p_ref‖ stays below `tol` to the end (NaN: never).
inline double settle_time(const Run& r, double t0, double tol) {
  double t_in = std::nan("");
  for (const auto& row : r.trace) {
    if (row.t < t0) continue;
    const bool in = (row.truth.p_W - row.reference.p_W).norm() < tol;
    if (!in) t_in = std::nan("");
    else if (std::isnan(t_in)) t_in = row.t;
  }
  return t_in;
}

/// First call at or after t0 from which the estimate stays valid to the end (NaN: never).
inline double valid_again(const std::vector<EstimatorCall>& calls, double t0) {
  double t_ok = std::nan("");
  for (const auto& c : calls) {
    if (c.t < t0) continue;
    if (!c.valid) t_ok = std::nan("");
    else if (std::isnan(t_ok)) t_ok = c.t;
  }
  return t_ok;
}

/// Mean of the estimated force over calls with t ∈ [t0, t1).
inline Eigen::Vector3d mean_force(const std::vector<EstimatorCall>& calls, double t0, double t1) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& c : calls)
    if (c.t >= t0 && c.t < t1) s += c.force, ++n;
  return n > 0 ? Eigen::Vector3d(s / n) : Eigen::Vector3d::Constant(std::nan(""));
}


/// Hover at p with the yaw reference stepping from 0 to `yaw` at t_step.
class YawStep final : public gust::sim::ReferenceProvider, public gust::ReferenceSource<double> {
 public:
  YawStep(const Eigen::Vector3d& p, double t_step, double yaw) : p_(p), t_step_(t_step), yaw_(yaw) {}
  void reset() override { t_ = 0.0; }
  Status update(double t, const gust::RigidBodyState<double>&) override {
    t_ = t;
    return Status::kOk;
  }
  const gust::ReferenceSource<double>& source() const override { return *this; }
  gust::PositionReference<double> reference_at(double tau) const noexcept override {
    gust::PositionReference<double> r;
    r.p_W = p_;
    r.tangent_W = Eigen::Vector3d::UnitX();
    r.yaw = t_ + tau < t_step_ ? 0.0 : yaw_;
    return r;
  }

 private:
  Eigen::Vector3d p_;
  double t_step_, yaw_, t_ = 0.0;
};

TEST_CASE("fault: motors saturating in a 90 deg yaw step - clipped, reported, yaw given up first", "[sim][fault]") {
  // The rotors' drag torque gives little yaw authority: the rate loop's demand in a 90° step
  // (≈ 0.4 N m) needs far more than the rotors' differential thrust can give, so the mixer
  // clips, says kSaturated and keeps the thrust and roll/pitch torque: the position is held
  // while the yaw turns at what is left.
  Scenario s = hover(6.0);
  constexpr double kTs = 2.0, kYaw = M_PI / 2;
  const Eigen::Vector3d p(0, 0, kHoverZ);
  s.reference = [p] { return std::make_unique<YawStep>(p, 2.0, M_PI / 2); };  // kTs, kYaw
  Probe est(s.sim.vehicle, s.sensor);
  const Run r = fly_pid(s, &est);
  int saturated = 0, at_limit = 0;
  double u_max = 0.0, u_min = 1.0, t_yaw90 = std::nan("");
  const double lo = s.sim.vehicle.command_min, hi = s.sim.vehicle.command_max;
  for (const auto& row : r.trace) {
    if (row.attitude_status == Status::kSaturated) ++saturated;
    u_max = std::max(u_max, row.commands.maxCoeff());
    u_min = std::min(u_min, row.commands.minCoeff());
    if (row.commands.minCoeff() <= lo + 1e-9 || row.commands.maxCoeff() >= hi - 1e-9) ++at_limit;
    if (std::isnan(t_yaw90) && row.t > kTs && row.rpy_truth.z() > 0.9 * kYaw) t_yaw90 = row.t;
  }
  int est_not_ok = 0;
  Status est_worst = Status::kOk;
  double f_max = 0.0;
  for (const auto& c : est.calls) {
    if (!gust::is_ok(c.status)) ++est_not_ok, est_worst = gust::worst(est_worst, c.status);
    if (c.t > 1.0) f_max = std::max(f_max, c.force.norm());
  }
  const double e = max_error(r, kTs), yaw_end = r.trace.back().rpy_truth.z();
  std::printf("fault motor saturation (90 deg yaw step): %d of %zu controller steps with a saturated mixer, %d with a "
              "command at its limit, commands in [%.3f, %.3f]; yaw at 90 %% after %.2f s, %.1f deg at the end; max "
              "position error %.2f cm; estimator: %d non-ok calls (worst %s), max |f_est| %.3f N\n",
              saturated, r.trace.size(), at_limit, u_min, u_max, t_yaw90 - kTs, yaw_end * 180 / M_PI, 100 * e,
              est_not_ok, gust::to_string(est_worst), f_max);
  CHECK(trace_finite(r));
  CHECK(saturated > 10);
  CHECK(at_limit > 0);
  CHECK(u_min >= lo);
  CHECK(u_max <= hi);
  CHECK(std::isfinite(t_yaw90));
  CHECK(std::abs(yaw_end - kYaw) < 2.0 * M_PI / 180);
  CHECK(e < 0.03);
  CHECK(r.controller_errors == 0);
  // The estimator is fed the clipped commands the ESCs got, so it stays finite, valid and sees
  // no external force.
  CHECK(est_not_ok == 0);
  CHECK(f_max < 0.15);
  CHECK(est.calls.back().valid);
}

TEST_CASE("fault: one rotor losing 30 percent thrust mid-flight - estimated as a disturbance, flight held",
          "[sim][fault]") {
  Scenario s = hover(10.0);
  s.sim.rotor_fault.rotor = 0;  // the front rotor (+x)
  s.sim.rotor_fault.t_on = 2.0;
  s.sim.rotor_fault.efficiency = 0.7;
  Probe est(s.sim.vehicle, s.sensor);
  const Run r = fly_pid(s, &est);
  // The thrust the autopilot's rotor map attributes to rotor 0 minus what it gives: the lost
  // thrust, a body-z force at the rotor the estimator must see as an external wrench.
  const auto& last = r.trace.back();
  const double lost = last.rotor_thrust(0) * (1.0 - 0.7) / 0.7;
  const Eigen::Vector3d f_expect = last.truth.q_W_B * Eigen::Vector3d(0, 0, -lost);
  const Eigen::Vector3d f_est = mean_force(est.calls, 8.0, 10.0);
  const double e_fault = max_error(r, 2.0), e_end = max_error(r, 9.0);
  std::printf("fault rotor loss 30 %%: lost thrust %.3f N; estimated f_z %.3f N (expected %.3f N), f_xy %.3f %.3f N; "
              "max error %.1f cm after the loss, %.1f cm in the last second (7-8 s after); estimate valid from %.2f s on\n",
              lost, f_est.z(), f_expect.z(), f_est.x(), f_est.y(), 100 * e_fault, 100 * e_end,
              valid_again(est.calls, 2.0));
  CHECK(trace_finite(r));
  CHECK(f_est.z() == Approx(f_expect.z()).epsilon(0.2));
  CHECK(f_est.head<2>().norm() < 0.1);
  // The sim's attitude controller (PX4-like, rate integrator limited to 5 rad/s^2) cannot
  // absorb the 0.13 N m pitch torque: the residual tilt is taken up slowly by the position
  // loop's integrator.
  CHECK(e_fault < 0.25);
  CHECK(e_end < 0.04);
  CHECK(e_end < 0.3 * e_fault);
  CHECK(r.controller_errors == 0);
  CHECK(est.calls.back().valid);
}

TEST_CASE("fault: a 0.5 s measurement dropout - the filter re-initialises, then recovers", "[sim][fault]") {
  Scenario s = hover(6.0);
  s.add_disturbances = [](gust::sim::Simulator<4>& sim) {
    sim.add_disturbance(std::make_unique<gust::sim::ProfileWrench>(
        gust::sim::ProfileWrench::constant(Eigen::Vector3d(0.3, 0.0, 0.0))));
  };
  constexpr double kT0 = 2.0, kT1 = 2.5;
  int dropped = 0;
  s.sensor_fault = [&dropped](gust::sim::StateMeasurement& z) {
    const bool drop = z.t >= kT0 && z.t < kT1;
    dropped += drop ? 1 : 0;
    return !drop;
  };
  Probe est(s.sim.vehicle, s.sensor);
  const Run r = fly_pid(s, &est);
  // The first sample after the gap: a gap > max_gap (0.5 s) re-initialises (kFallback, kHealthGap).
  const EstimatorCall* resumed = nullptr;
  for (const auto& c : est.calls)
    if (c.t >= kT1 && c.status == Status::kFallback && (c.reasons & gust::kHealthGap) != 0u) {
      resumed = &c;
      break;
    }
  const double t_valid = valid_again(est.calls, kT1);
  const double e_drop = max_error(r, kT0, kT1 + 1.0), e_end = max_error(r, 5.0);
  std::printf("fault dropout 0.5 s: %d samples dropped; re-initialised at %.2f s (gap reported), estimate valid again at "
              "%.2f s (%.2f s after the dropout); max error %.1f cm around it, %.1f cm in the last second\n",
              dropped, resumed != nullptr ? resumed->t : -1.0, t_valid, t_valid - kT1, 100 * e_drop, 100 * e_end);
  CHECK(trace_finite(r));
  CHECK(dropped == 50);
  REQUIRE(resumed != nullptr);
  CHECK(resumed->t < kT1 + 0.05);
  CHECK(std::isfinite(t_valid));
  CHECK(t_valid - kT1 < 2.0);
  CHECK(e_drop < 0.1);
  CHECK(e_end < 0.02);
  CHECK(r.controller_errors == 0);
  // The re-initialised filter converges to the same force.
  CHECK((mean_force(est.calls, 5.0, 6.0) - Eigen::Vector3d(0.3, 0, 0)).norm() < 0.05);
}

TEST_CASE("fault: a 20 cm mocap glitch for one sample - gated, no transient", "[sim][fault]") {
  Scenario s = hover(4.0);
  constexpr double kTg = 2.0;
  s.sensor_fault = [](gust::sim::StateMeasurement& z) {
    if (std::abs(z.t - kTg) < 1e-6) z.state.p_W.x() += 0.20;
    return true;
  };
  Probe est(s.sim.vehicle, s.sensor);
  const Run r = fly_pid(s, &est);
  const Eigen::Vector3d f_before = mean_force(est.calls, 1.5, kTg);
  double f_jump = 0.0;
  int gated = 0;
  Status glitch_status = Status::kOk;
  for (const auto& c : est.calls) {
    if (c.t >= kTg && c.t < kTg + 1.0) f_jump = std::max(f_jump, (c.force - f_before).norm());
    if (c.status == Status::kGated) ++gated;
    if (c.t > kTg && c.t < kTg + 0.03 && c.status != Status::kOk) glitch_status = c.status;
  }
  const double e = max_error(r, kTg, 4.0);
  std::printf("fault mocap glitch 20 cm: %d sample(s) gated (status %s at the glitch); force estimate moved by at most "
              "%.3f N; max true position error after it %.2f cm\n",
              gated, gust::to_string(glitch_status), f_jump, 100 * e);
  CHECK(trace_finite(r));
  CHECK(gated >= 1);
  CHECK(gated <= 2);
  CHECK(f_jump < 0.1);
  CHECK(e < 0.02);
  CHECK(est.calls.back().valid);
}

TEST_CASE("fault: the estimator clock jumps +1000 s - rejected, then re-initialised in the new time base",
          "[sim][fault]") {
  Scenario s = hover(6.0);
  s.add_disturbances = [](gust::sim::Simulator<4>& sim) {
    sim.add_disturbance(std::make_unique<gust::sim::ProfileWrench>(
        gust::sim::ProfileWrench::constant(Eigen::Vector3d(0.0, 0.3, 0.0))));
  };
  constexpr double kTj = 2.0;
  Probe est(s.sim.vehicle, s.sensor, kTj, 1000.0);
  const Run r = fly_pid(s, &est);
  const auto& cfg = est.ekf().front_end().config();
  int rejected = 0, clock_faults = 0;
  double t_reinit = std::nan("");
  bool fault_health = false;
  for (const auto& c : est.calls) {
    if (c.t < kTj) continue;
    if (c.status == Status::kInvalidDt) ++rejected;
    if ((c.reasons & gust::kHealthClockFault) != 0u) ++clock_faults;
    if (std::isnan(t_reinit) && c.status == Status::kFallback) t_reinit = c.t;
    fault_health = fault_health || c.health == EstimatorHealth::kFault;
  }
  const double t_valid = valid_again(est.calls, kTj);
  std::printf("fault clock jump +1000 s: %d samples rejected (kInvalidDt, clock fault flagged on %d), re-initialised at "
              "%.2f s, valid again at %.2f s; front-end time %.2f s at the end; max error %.1f cm\n",
              rejected, clock_faults, t_reinit, t_valid, est.ekf().front_end().time(), 100 * max_error(r, kTj));
  CHECK(trace_finite(r));
  CHECK(rejected == cfg.clock_recovery_count - 1);
  CHECK(clock_faults >= rejected);
  CHECK(t_reinit < kTj + 0.2);
  CHECK_FALSE(fault_health);
  CHECK(std::isfinite(t_valid));
  CHECK(t_valid - t_reinit < 2.0);
  CHECK(est.ekf().front_end().time() > 1000.0);  // running in the new time base
  CHECK((mean_force(est.calls, 5.0, 6.0) - Eigen::Vector3d(0, 0.3, 0)).norm() < 0.05);
  CHECK(max_error(r, kTj) < 0.02);
}

TEST_CASE("fault: battery sag to cut-off - degraded, then input rejected and the estimate withdrawn, flight continues",
          "[sim][fault]") {
  Scenario s = hover(6.0);
  // A 3S pack at 20 % charge with a 20 mAh capacity: the discharge to empty (open-circuit 3.3 V
  // per cell, ≈ 3.2 V under the hover load) that takes minutes on the real pack takes ≈ 2 s.
  s.sim.battery.initial_soc = 0.2;
  s.sim.battery.capacity_Ah = 0.02;
  Probe est(s.sim.vehicle, s.sensor);
  const Run r = fly_pid(s, &est);
  const auto& map = s.sim.vehicle.rotor_map[0];
  const double v_reject = map.voltage_min * (1.0 - est.ekf().front_end().config().voltage_margin);
  double t_degraded = std::nan(""), t_rejected = std::nan(""), t_fault = std::nan(""), t_invalid = std::nan("");
  for (const auto& c : est.calls) {
    if (std::isnan(t_degraded) && c.health == EstimatorHealth::kDegraded && (c.reasons & gust::kHealthVoltageOutOfRange))
      t_degraded = c.t;
    if (std::isnan(t_rejected) && (c.reasons & gust::kHealthInputRejected)) t_rejected = c.t;
    if (std::isnan(t_fault) && c.health == EstimatorHealth::kFault) t_fault = c.t;
    if (std::isnan(t_invalid) && c.t > 1.0 && !c.valid) t_invalid = c.t;
  }
  double v_min = 1e9;
  for (const auto& row : r.trace) v_min = std::min(v_min, row.voltage);
  std::printf("fault battery sag: voltage down to %.2f V (%.2f V/cell; maps calibrated from %.2f V, rejected below %.2f V); "
              "degraded at %.2f s, input rejected at %.2f s, fault at %.2f s, estimate invalid from %.2f s; max error "
              "%.1f cm, %.1f cm in the last second\n",
              v_min, v_min / s.sim.battery.cells, map.voltage_min, v_reject, t_degraded, t_rejected, t_fault, t_invalid,
              100 * max_error(r, 1.0), 100 * max_error(r, 5.0));
  CHECK(trace_finite(r));
  CHECK(v_min < v_reject);
  CHECK(std::isfinite(t_degraded));
  CHECK(std::isfinite(t_rejected));
  CHECK(t_degraded < t_rejected);
  CHECK(std::isfinite(t_fault));
  CHECK(t_rejected < t_fault);
  CHECK_FALSE(est.calls.back().valid);
  CHECK(max_error(r, 1.0) < 0.1);
  CHECK(r.controller_errors == 0);
}

TEST_CASE("fault: an estimator given a 20 percent heavier mass - its force estimate absorbs 0.2 m g", "[sim][fault]") {
  Scenario s = hover(5.0);
  auto wrong = s.sim.vehicle;
  wrong.mass *= 1.2;
  Probe est(wrong, s.sensor);
  // Judged alone (the controller does not use it), as the weight-drop tests judge the filter.
  const Run r = fly_pid(s, &est, false);
  const double m = s.sim.vehicle.mass;
  const Eigen::Vector3d f = mean_force(est.calls, 3.0, 5.0);
  std::printf("fault wrong mass +20 %%: estimated f_ext %.3f %.3f %.3f N; 0.2 m g = %.3f N\n", f.x(), f.y(), f.z(),
              0.2 * m * gust::kGravity);
  CHECK(trace_finite(r));
  CHECK(f.z() == Approx(0.2 * m * gust::kGravity).epsilon(0.1));
  CHECK(f.head<2>().norm() < 0.05);
  CHECK(est.calls.back().valid);
  CHECK(max_error(r, 1.0) < 0.02);
}

/// The MPC between t0 and t1 with a QP that cannot finish: the interior point method alone,
/// one iteration, no polish, complementarity to 1e-300. An interior point keeps every
/// multiplier and constraint slack strictly positive, so its complementarity is never that
/// small and every call fails. (An unreachable stationarity tolerance no longer does it: a
/// residual at the rounding floor of its terms is accepted, mpc/qp/rounding_floor.hpp.)
class QpSabotage final : public gust::PositionController<double> {
 public:
  struct Call {
    double t;
    Status status;
    gust::mpc::FallbackKind fallback;
    bool finite;
  };
  QpSabotage(gust::mpc::MpcController<double>& mpc, double t0, double t1)
      : mpc_(mpc), t0_(t0), t1_(t1), good_(mpc.config().sqp), bad_(good_) {
    bad_.qp.algorithm = gust::mpc::QpAlgorithm::kInteriorPoint;
    bad_.qp.max_iter_ipm = 1;
    bad_.qp.polish = false;
    bad_.qp.tol_comp = 1e-300;
    calls.reserve(4096);
  }
  Status compute(const gust::ControllerInput<double>& in, gust::AttitudeThrustSetpoint<double>* out) noexcept override {
    const bool want = in.t >= t0_ && in.t < t1_;
    if (want != sabotaged_) {
      set_ok_ = set_ok_ && mpc_.set_sqp_options(want ? bad_ : good_) == Status::kOk;
      sabotaged_ = want;
    }
    const Status s = mpc_.compute(in, out);
    calls.push_back({in.t, s, mpc_.sqp_stats().fallback, std::isfinite(out->thrust) && out->q_W_B.coeffs().allFinite()});
    return s;
  }
  void reset() noexcept override {
    if (sabotaged_) mpc_.set_sqp_options(good_);
    sabotaged_ = false;
    mpc_.reset();
    calls.clear();
  }
  const char* name() const noexcept override { return "mpc+qp_sabotage"; }
  bool set_ok() const { return set_ok_; }
  std::vector<Call> calls;

 private:
  gust::mpc::MpcController<double>& mpc_;
  double t0_, t1_;
  gust::mpc::SqpOptions<double> good_, bad_;
  bool sabotaged_ = false, set_ok_ = true;
};

TEST_CASE("fault: the MPC's QP failing on purpose - fallback used, status reported, flight continues",
          "[sim][fault][mpc]") {
  Scenario s = hover(10.0);
  s.add_disturbances = [](gust::sim::Simulator<4>& sim) {
    sim.add_disturbance(std::make_unique<gust::sim::ProfileWrench>(
        gust::sim::ProfileWrench::constant(Eigen::Vector3d(0.3, 0.0, 0.0))));
  };
  // 2.3 s of failures: longer than the plan (N Ts = 2 s), so both fallbacks are seen.
  constexpr double kT0 = 2.0, kT1 = 4.3;
  gust::mpc::MpcController<double> mpc;
  QpSabotage ctrl(mpc, kT0, kT1);
  Probe est(s.sim.vehicle, s.sensor);
  const Run r = gust::sim::run_scenario<4>(s, ctrl, &est);
  int failed = 0, in_window = 0, shifted = 0, hovered = 0, not_ok_outside = 0, non_finite = 0;
  double t_first_hover = std::nan("");
  for (const auto& c : ctrl.calls) {
    non_finite += c.finite ? 0 : 1;
    if (c.t >= kT0 && c.t < kT1) {
      ++in_window;
      failed += c.status == Status::kQpFailure ? 1 : 0;
      shifted += c.fallback == gust::mpc::FallbackKind::kShiftedPrevious ? 1 : 0;
      if (c.fallback == gust::mpc::FallbackKind::kHover) {
        ++hovered;
        if (std::isnan(t_first_hover)) t_first_hover = c.t;
      }
    } else if (c.t > 1.0 && !gust::is_ok(c.status)) {
      ++not_ok_outside;
    }
  }
  const double e_window = max_error(r, kT0, kT1), settle = settle_time(r, kT1, 0.03);
  std::printf("fault MPC QP failure: %d of %d calls in the window returned kQpFailure; fallback: shifted plan on %d, "
              "hover on %d (from %.2f s); max error %.1f cm in the window; within 3 cm %.2f s after it; %d non-ok calls "
              "outside it (after 1 s)\n",
              failed, in_window, shifted, hovered, t_first_hover, 100 * e_window, settle - kT1, not_ok_outside);
  CHECK(ctrl.set_ok());
  CHECK(trace_finite(r));
  CHECK(non_finite == 0);
  CHECK(in_window > 200);
  CHECK(failed == in_window);
  CHECK(shifted > 0);
  CHECK(hovered > 0);
  CHECK(t_first_hover - kT0 == Approx(2.0).margin(0.05));  // the plan's horizon N Ts
  CHECK(not_ok_outside == 0);
  CHECK(e_window < 0.4);
  CHECK(std::isfinite(settle));
  CHECK(settle - kT1 < 4.0);
  CHECK(max_error(r, 9.0) < 0.02);
}

// ------------------------------------------------------------------------------------------
// Soak.

/// Random gusts: piecewise-constant force (and a small torque) targets at random instants,
/// approached with a 0.5 s lag; calm about a third of the time.
class RandomGusts final : public gust::sim::Disturbance {
 public:
  const char* name() const noexcept override { return "random_gusts"; }
  void reset(std::uint64_t seed) override {
    rng_ = gust::sim::Random::stream(seed, 0x6057ull);
    f_.setZero(), eta_.setZero(), f_target_.setZero(), eta_target_.setZero();
    t_next_ = 1.0;
  }
  void apply(const gust::sim::DisturbanceContext&, Eigen::Vector3d& f_W, Eigen::Vector3d& eta_B) const override {
    f_W += f_;
    eta_B += eta_;
  }
  void advance(double t, double dt) override {
    if (t >= t_next_) {
      const bool calm = rng_.uniform() < 0.3;
      const double mag = calm ? 0.0 : 0.2 + 1.3 * rng_.uniform();  // [N]
      const double dir = 2.0 * M_PI * rng_.uniform();
      f_target_ = Eigen::Vector3d(mag * std::cos(dir), mag * std::sin(dir), calm ? 0.0 : 1.0 * (rng_.uniform() - 0.5));
      for (int i = 0; i < 3; ++i) eta_target_(i) = calm ? 0.0 : 0.02 * (2.0 * rng_.uniform() - 1.0);
      t_next_ = t + 2.0 + 8.0 * rng_.uniform();
    }
    const double a = 1.0 - std::exp(-dt / 0.5);
    f_ += a * (f_target_ - f_);
    eta_ += a * (eta_target_ - eta_);
  }

 private:
  gust::sim::Random rng_{1};
  Eigen::Vector3d f_ = Eigen::Vector3d::Zero(), eta_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d f_target_ = Eigen::Vector3d::Zero(), eta_target_ = Eigen::Vector3d::Zero();
  double t_next_ = 1.0;
};

/// Random waypoints in a 8 m × 8 m × 2 m box, flown one straight segment at a time by the
/// path guidance at 1 m/s, with a 3–8 s hover at each.
class WaypointTour final : public gust::sim::ReferenceProvider {
 public:
  WaypointTour(std::uint64_t seed, int* segments) : seed_(seed), segments_(segments) { reset(); }
  void reset() override {
    rng_ = gust::sim::Random::stream(seed_, 0x7017ull);
    at_ = Eigen::Vector3d(0, 0, kHoverZ);
    t_next_ = 0.0;  // the first segment is set by the first update()
    guidance_.set_speed(1.0);
    *segments_ = 0;
  }
  Status update(double t, const gust::RigidBodyState<double>& measured) override {
    if (t >= t_next_) {
      const Eigen::Vector3d next(8.0 * rng_.uniform() - 4.0, 8.0 * rng_.uniform() - 4.0, 1.0 + 2.0 * rng_.uniform());
      guidance_.set_path({at_, next});
      guidance_.reset();
      t_next_ = t + (next - at_).norm() / 1.0 + 3.0 + 5.0 * rng_.uniform();
      at_ = next;
      ++*segments_;
    }
    return guidance_.update(measured.p_W);
  }
  const gust::ReferenceSource<double>& source() const override { return guidance_; }

 private:
  std::uint64_t seed_;
  int* segments_;
  gust::sim::Random rng_{1};
  gust::PathGuidance<double> guidance_;
  Eigen::Vector3d at_;
  double t_next_ = 0.0;
};

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// Median of each of `chunks` equal consecutive parts of v.
inline std::vector<double> chunk_medians(const std::vector<float>& v, int chunks) {
  std::vector<double> out;
  const std::size_t n = v.size() / static_cast<std::size_t>(chunks);
  for (int c = 0; c < chunks && n > 0; ++c) {
    std::vector<float> part(v.begin() + static_cast<long>(c * n), v.begin() + static_cast<long>((c + 1) * n));
    std::nth_element(part.begin(), part.begin() + static_cast<long>(n / 2), part.end());
    out.push_back(part[n / 2]);
  }
  return out;
}

/// The EKF adapter with a health check of the filter after every call and its per-call time.
class SoakEstimator final : public gust::sim::EstimatorAdapter<4> {
 public:
  SoakEstimator(const gust::VehicleParams<double, 4>& v, const gust::sim::StateSensorParams& s)
      : ekf_("ekf", v, gust::sim::tuning_for(s)) {
    times.reserve(400000);
  }
  const char* name() const noexcept override { return "ekf+soak"; }
  void attach(const gust::sim::Simulator<4>* sim) override {
    sim_ = sim;
    ekf_.attach(sim);
  }
  void reset() override { ekf_.reset(); }
  Status update(double t, const gust::sim::StateMeasurement& z, const Eigen::Matrix<double, 4, 1>& u,
                double voltage) override {
    const auto t0 = Clock::now();
    const Status s = ekf_.update(t, z, u, voltage);
    times.push_back(static_cast<float>(seconds_since(t0)));
    if (!gust::is_ok(s)) {
      ++by_status[static_cast<std::size_t>(s) % by_status.size()];
      if (first_not_ok < 0.0) first_not_ok = t;
    }
    const auto& P = ekf_.front_end().filter().covariance();
    if (!P.allFinite()) ++cov_not_finite;
    max_asym = std::max(max_asym, (P - P.transpose()).cwiseAbs().maxCoeff());
    if (llt_.compute(P).info() != Eigen::Success) ++cov_not_pd;
    max_trace = std::max(max_trace, P.trace());
    if (t > 10.0) max_trace_steady = std::max(max_trace_steady, P.trace());
    const auto w = ekf_.estimate();
    if (!w.force_W.allFinite() || !w.torque_B.allFinite()) ++estimate_not_finite;
    if (w.valid) {
      ++valid_calls;
      const Eigen::Vector3d e = w.force_W - sim_->truth().f_ext_W;
      force_err2 += e.squaredNorm();
      max_force_err = std::max(max_force_err, e.norm());
    }
    ++calls;
    if (ekf_.front_end().health() == EstimatorHealth::kFault) ++fault_calls;
    return s;
  }
  gust::WrenchEstimate<double> estimate() const override { return ekf_.estimate(); }
  const gust::sim::Simulator<4>* sim() const { return sim_; }

  std::vector<float> times;
  std::array<long, 32> by_status{};
  double first_not_ok = -1.0;
  long calls = 0, valid_calls = 0, fault_calls = 0, cov_not_finite = 0, cov_not_pd = 0, estimate_not_finite = 0;
  double max_trace = 0.0, max_trace_steady = 0.0, max_asym = 0.0, force_err2 = 0.0, max_force_err = 0.0;

 private:
  gust::sim::EkfEstimator ekf_;
  const gust::sim::Simulator<4>* sim_ = nullptr;
  using Covariance = std::decay_t<decltype(std::declval<const gust::sim::EkfEstimator&>().front_end().filter().covariance())>;
  Eigen::LLT<Covariance> llt_;
};

/// A controller wrapper that times each call and keeps the tracking-error statistics against
/// the truth (through the estimator's simulator pointer).
class SoakController final : public gust::PositionController<double> {
 public:
  SoakController(gust::PositionController<double>& inner, const SoakEstimator& est) : inner_(inner), est_(est) {
    times.reserve(400000);
  }
  Status compute(const gust::ControllerInput<double>& in, gust::AttitudeThrustSetpoint<double>* out) noexcept override {
    const auto t0 = Clock::now();
    const Status s = inner_.compute(in, out);
    times.push_back(static_cast<float>(seconds_since(t0)));
    ++calls;
    if (!gust::is_ok(s)) ++not_ok;
    if (!std::isfinite(out->thrust) || !out->q_W_B.coeffs().allFinite()) ++not_finite;
    const auto& truth = est_.sim()->truth();
    if (!truth.state.p_W.allFinite() || !truth.state.v_W.allFinite()) ++not_finite;
    const double e = (truth.state.p_W - in.reference->reference_at(0.0).p_W).norm();
    err2 += e * e;
    if (e > max_err) max_err = e, t_max_err = in.t;
    return s;
  }
  void reset() noexcept override { inner_.reset(); }
  const char* name() const noexcept override { return inner_.name(); }

  std::vector<float> times;
  long calls = 0, not_ok = 0, not_finite = 0;
  double err2 = 0.0, max_err = 0.0, t_max_err = 0.0;

 private:
  gust::PositionController<double>& inner_;
  const SoakEstimator& est_;
};

inline double soak_seconds() {
  const char* env = std::getenv("GUST_SOAK_SECONDS");
  const double d = env != nullptr ? std::atof(env) : 3600.0;
  return d > 10.0 ? d : 3600.0;
}

inline void soak(const char* label, gust::PositionController<double>& controller) {
  Scenario s = gust::sim::hover_scenario(soak_seconds());
  s.name = "soak";
  s.add_disturbances = [](gust::sim::Simulator<4>& sim) {
    sim.add_disturbance(std::make_unique<RandomGusts>());
    sim.add_disturbance(std::make_unique<gust::sim::AerodynamicDrag>());
  };
  // The pack never empties in the soak: its state of charge is held by a huge capacity.
  s.sim.battery.capacity_Ah = 1e4;
  int segments = 0;
  s.reference = [&segments] { return std::make_unique<WaypointTour>(15, &segments); };
  SoakEstimator est(s.sim.vehicle, s.sensor);
  SoakController ctrl(controller, est);
  gust::sim::RunOptions opt;
  opt.seed = 15;
  opt.keep_trace = false;
  const auto wall0 = Clock::now();
  const Run r = gust::sim::run_scenario<4>(s, ctrl, &est, opt);
  const double wall = seconds_since(wall0);
  const auto ce = chunk_medians(est.times, 10), cc = chunk_medians(ctrl.times, 10);
  const double drift_e = ce.back() / ce.front(), drift_c = cc.back() / cc.front();
  std::printf("soak %s: %.0f s simulated in %.0f s wall, %d waypoints; position error RMS %.2f cm, max %.1f cm (at %.0f s); "
              "controller %ld calls, %ld not ok, %ld non-finite; EKF %ld calls (%ld valid, %ld in fault), force error "
              "RMS %.3f N, max %.3f N (vs the true disturbance); covariance: max trace %.4g (%.4g after the first 10 s), max asymmetry %.2g, "
              "%ld not PD, %ld not finite; %ld non-finite estimates\n",
              label, s.duration_s, wall, segments, 100 * std::sqrt(ctrl.err2 / ctrl.calls),
              100 * ctrl.max_err, ctrl.t_max_err, ctrl.calls, ctrl.not_ok, ctrl.not_finite, est.calls, est.valid_calls,
              est.fault_calls, est.valid_calls > 0 ? std::sqrt(est.force_err2 / est.valid_calls) : 0.0,
              est.max_force_err, est.max_trace, est.max_trace_steady, est.max_asym, est.cov_not_pd, est.cov_not_finite,
              est.estimate_not_finite);
  std::printf("soak %s: EKF front-end statuses other than ok:", label);
  for (std::size_t i = 0; i < est.by_status.size(); ++i)
    if (est.by_status[i] > 0) std::printf(" %s x %ld", gust::to_string(static_cast<Status>(i)), est.by_status[i]);
  std::printf(" (first at %.2f s)\n", est.first_not_ok);
  std::printf("soak %s per-call time medians by 10 %% chunk [us]: EKF", label);
  for (double v : ce) std::printf(" %.1f", 1e6 * v);
  std::printf("; controller");
  for (double v : cc) std::printf(" %.1f", 1e6 * v);
  std::printf("\nsoak %s per-call time drift (last / first 10 %%): EKF %.2f, controller %.2f\n", label, drift_e, drift_c);
  CHECK(ctrl.not_finite == 0);
  CHECK(est.estimate_not_finite == 0);
  CHECK(est.cov_not_finite == 0);
  CHECK(est.cov_not_pd == 0);
  CHECK(est.max_asym < 1e-9 * std::max(1.0, est.max_trace));
  CHECK(est.max_trace < 1e3);
  CHECK(est.fault_calls == 0);
  CHECK(ctrl.max_err < 1.0);
  // Non-ok front-end steps: only the outlier gate (kGated, by design: the 99.9 % gate on a
  // sample at the edge of a gust), and rarely.
  long not_ok_other = 0;
  for (std::size_t i = 0; i < est.by_status.size(); ++i)
    if (static_cast<Status>(i) != Status::kGated) not_ok_other += est.by_status[i];
  CHECK(not_ok_other == 0);
  CHECK(est.by_status[static_cast<std::size_t>(Status::kGated)] < est.calls / 1000);
  CHECK(r.estimator_errors == est.by_status[static_cast<std::size_t>(Status::kGated)]);
  // A gross check only (the machine is shared): no per-call time growth by 3x or more.
  CHECK(drift_e < 3.0);
  CHECK(drift_c < 3.0);
}

TEST_CASE("soak: one simulated hour of random gusts and waypoints, EKF + MPC", "[sim][soak][.soak]") {
  gust::mpc::MpcController<double> mpc;
  soak("EKF+MPC", mpc);
}

TEST_CASE("soak: one simulated hour of random gusts and waypoints, EKF + PID", "[sim][soak][.soak]") {
  gust::PidPositionController<double> pid;
  soak("EKF+PID", pid);
}

}  // namespace gust_faults
