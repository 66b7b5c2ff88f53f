// Issue 11, "Must show" 1: the default-tuned disturbance filters respond alike on any
// multirotor. Quads and hexas of 0.5, 1.5 and 3 kg with different inertias (tests/helpers/
// sim_vehicles.hpp), mocap and GPS grade, filter rates 50, 100 and 200 Hz (the state estimator's
// output at the same rate), EKF and UKF. The tuning is the library preset for the sensor grade
// (sim::tuning_for), the vehicle's own mass, inertia and rotor maps; nothing is set per vehicle.
//
// Two closed-loop hover runs per configuration with the same seed (PID, no disturbance
// feed-forward, so the estimator is judged alone), one without disturbance (the base run) and
// one with three steps:
//   t = 5 s         force step +10 % of the weight along x_W;
//   t = 7.5 s       force step −10 % of the weight along z_W (a payload hooked on);
//   t = 10 s        torque step J ⊙ (2, −1.5, 1) rad/s² (body frame), end at 11.5 s.
// t90: time from the step until the estimate first covers 90 % of the truth's change, read on
// (step run − base run), which cancels the sensor noise of the seed (see step_run), searched
// until the next step. Steady-state σ: per axis, of the base run's force estimate over
// [2.5, 11.5] s (hover, no disturbance).
// Bars (issue 11): force t90 ≤ 0.5 s at mocap, ≤ 0.8 s at GPS grade; torque t90 ≤ 0.3 s (every
// stepped axis); steady-state force σ ≤ 1 % of the weight at mocap grade (largest axis).
//
// Cost (CI budget): the EKF runs the full matrix (6 vehicles × 2 grades × 3 rates). The UKF runs
// every vehicle and grade at 100 Hz (the UKF's figures match the EKF's to ≈ 1e-4 where both
// run); the full UKF matrix, 50 and 200 Hz included, is the [.soak] case.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <array>
#include <memory>
#include <vector>

#include "gust/control/pid.hpp"
#include "gust/sim/filter_estimator.hpp"
#include "helpers/sim_vehicles.hpp"

namespace {

using gust::sim::StateSensorParams;
using gust_test::SimVehicle;

constexpr double kForceX = 5.0, kForceZ = 7.5, kTorque = 10.0, kEnd = 11.5;
constexpr double kSigmaFrom = 2.5;

struct Figures {
  double t90_fx = NAN, t90_fz = NAN, t90_torque = NAN;  ///< [s], paired (noise cancelled); torque: slowest axis
  double raw_fx = NAN, raw_fz = NAN;                    ///< [s], the step run alone (noise included), info only
  double sigma_f = NAN;                                 ///< largest axis, % of the weight
  double sigma_t = NAN;                                 ///< largest axis, rad/s² (σ_η,i / J_ii)
  int estimator_errors = 0;
};

using Row6 = std::array<double, 6>;  // estimate f_W, η_B  or truth f_W, η_B

template <int N>
std::vector<Row6> series(const std::vector<gust::sim::TraceRow<N>>& trace, bool truth) {
  std::vector<Row6> out(trace.size());
  for (std::size_t k = 0; k < trace.size(); ++k)
    for (int i = 0; i < 3; ++i) {
      const auto& r = trace[k];
      out[k][static_cast<std::size_t>(i)] = truth ? r.f_ext_true(i) : r.estimate.force_W(i);
      out[k][static_cast<std::size_t>(i + 3)] = truth ? r.eta_ext_true(i) : r.estimate.torque_B(i);
    }
  return out;
}

// t90 of component c (0–2 force, 3–5 torque) for a step at t0, searched in [t0, t1): the first
// time the estimate's change from its 1 s mean before the step covers 90 % of the truth's.
double t90(const std::vector<double>& t, const std::vector<Row6>& est, const std::vector<Row6>& tru, double t0,
           double t1, int c) {
  const auto ci = static_cast<std::size_t>(c);
  double e0 = 0, tr0 = 0, tr1 = 0;
  int n = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t[k] >= t0 - 1.0 && t[k] < t0) e0 += est[k][ci], tr0 += tru[k][ci], ++n;
    if (t[k] >= t0 && t[k] < t1) tr1 = tru[k][ci];
  }
  if (n == 0) return NAN;
  e0 /= n, tr0 /= n;
  const double change = tr1 - tr0;
  for (std::size_t k = 0; k < t.size(); ++k)
    if (t[k] >= t0 && t[k] < t1 && (est[k][ci] - e0) / change >= 0.9) return t[k] - t0;
  return NAN;
}

// Two runs with the same seed: with the steps and without (the base run). The sensor noise of a
// seed does not depend on the state, so est(step) − est(base) is the filter's response to the
// steps with the noise all but cancelled, and truth(step) − truth(base) is the steps: t90 is
// read on these differences (the response to a noise-free step, with the closed loop, gains and
// gates of a noisy flight). A single noisy run's t90 at GPS grade is dominated by the slow
// attitude wander (≈ 1–2 % of the weight, i.e. 10–20 % of the step) and ranges 0.3–1.6 s
// between seeds, so it is printed (raw) but not checked. σ is the base run's, over [2.5, 11.5] s.
template <class Filter, int N>
Figures step_run(const SimVehicle& veh, const StateSensorParams& sensor, double rate_hz, std::uint64_t seed) {
  auto sc = gust_test::vehicle_hover_scenario<N>(veh, sensor, rate_hz, kEnd);
  const double W = veh.weight();
  const Eigen::Vector3d torque = veh.J.cwiseProduct(Eigen::Vector3d(2.0, -1.5, 1.0));
  gust::PidPositionController<double>::Config pc;
  pc.setpoint.mass = veh.mass;
  pc.setpoint.max_thrust = 0.95 * veh.thrust_to_weight * W;
  pc.setpoint.min_thrust = 0.1 * W;
  pc.disturbance_feedforward = false;
  gust::sim::RunOptions opt;
  opt.seed = seed;
  const auto run = [&] {
    gust::PidPositionController<double> pid(pc);
    gust::sim::FilterEstimator<Filter, N> est("est", sc.sim.vehicle, gust::sim::tuning_for(sensor));
    return gust::sim::run_scenario<N>(sc, pid, &est, opt);
  };
  const auto base = run();
  sc.add_disturbances = [W, torque](gust::sim::Simulator<N>& sim) {
    gust::sim::ProfileWrench::Params fx, fz, tq;
    fx.force_W = Eigen::Vector3d(0.1 * W, 0, 0), fx.t_on = kForceX;
    fz.force_W = Eigen::Vector3d(0, 0, -0.1 * W), fz.t_on = kForceZ;
    tq.torque_B = torque, tq.t_on = kTorque;
    sim.add_disturbance(std::make_unique<gust::sim::ProfileWrench>(fx));
    sim.add_disturbance(std::make_unique<gust::sim::ProfileWrench>(fz));
    sim.add_disturbance(std::make_unique<gust::sim::ProfileWrench>(tq));
  };
  const auto step = run();
  REQUIRE(step.trace.size() == base.trace.size());

  Figures f;
  f.estimator_errors = base.estimator_errors + step.estimator_errors;
  std::vector<double> t(step.trace.size());
  for (std::size_t k = 0; k < t.size(); ++k) t[k] = step.trace[k].t;
  const auto es = series<N>(step.trace, false), eb = series<N>(base.trace, false);
  const auto ts = series<N>(step.trace, true), tb = series<N>(base.trace, true);
  std::vector<Row6> de(t.size()), dt(t.size());
  for (std::size_t k = 0; k < t.size(); ++k)
    for (std::size_t c = 0; c < 6; ++c) de[k][c] = es[k][c] - eb[k][c], dt[k][c] = ts[k][c] - tb[k][c];
  f.t90_fx = t90(t, de, dt, kForceX, kForceZ, 0);
  f.t90_fz = t90(t, de, dt, kForceZ, kTorque, 2);
  f.raw_fx = t90(t, es, ts, kForceX, kForceZ, 0);
  f.raw_fz = t90(t, es, ts, kForceZ, kTorque, 2);
  f.t90_torque = 0.0;  // slowest axis; NaN if any axis never reaches 90 %
  for (int c = 3; c < 6; ++c) {
    const double tc = t90(t, de, dt, kTorque, kEnd + 1.0, c);
    f.t90_torque = std::isfinite(tc) && std::isfinite(f.t90_torque) ? std::max(f.t90_torque, tc) : NAN;
  }
  Eigen::Vector3d s = Eigen::Vector3d::Zero(), s2 = s, st = s, st2 = s;
  int n = 0;
  for (const auto& row : base.trace)
    if (row.t >= kSigmaFrom) {
      const Eigen::Vector3d a = row.estimate.torque_B.cwiseQuotient(veh.J);
      s += row.estimate.force_W, s2 += row.estimate.force_W.cwiseAbs2();
      st += a, st2 += a.cwiseAbs2();
      ++n;
    }
  const Eigen::Vector3d var = (s2 - s.cwiseAbs2() / n) / (n - 1), vart = (st2 - st.cwiseAbs2() / n) / (n - 1);
  f.sigma_f = 100.0 * var.cwiseMax(0.0).cwiseSqrt().maxCoeff() / W;
  f.sigma_t = vart.cwiseMax(0.0).cwiseSqrt().maxCoeff();
  return f;
}

bool is_mocap(const StateSensorParams& s) { return s.grade == gust::SensorGrade::kMocap; }

void print_header(const char* filter) {
  std::printf("\nissue 11 vehicle scaling, %s, defaults (tuning_for(sensor)); force steps 10 %% W, torque J*(2,-1.5,1) rad/s^2\n",
              filter);
  std::printf("%-14s %-6s %5s  %8s %8s %8s  %9s %11s   %7s %7s\n", "vehicle", "sensor", "rate", "t90_fx", "t90_fz",
              "t90_tq", "sig_f[%W]", "sig_a[r/s2]", "raw_fx", "raw_fz");
}

void check(const char* filter, const SimVehicle& v, const StateSensorParams& sensor, double rate, const Figures& f) {
  const bool mocap = is_mocap(sensor);
  std::printf("%-14s %-6s %5.0f  %8.3f %8.3f %8.3f  %9.4f %11.4f   %7.3f %7.3f\n", v.name, mocap ? "mocap" : "gps",
              rate, f.t90_fx, f.t90_fz, f.t90_torque, f.sigma_f, f.sigma_t, f.raw_fx, f.raw_fz);
  std::fflush(stdout);
  INFO(filter << " " << v.name << " (" << v.mass << " kg, " << v.rotors() << " rotors) " << (mocap ? "mocap" : "gps")
              << " at " << rate << " Hz: force t90 x " << f.t90_fx << " s, z " << f.t90_fz << " s; torque t90 "
              << f.t90_torque << " s; steady force sigma " << f.sigma_f << " % of the weight");
  const double force_bar = mocap ? 0.5 : 0.8;
  CHECK(f.estimator_errors == 0);
  CHECK(f.t90_fx <= force_bar);
  CHECK(f.t90_fz <= force_bar);
  CHECK(f.t90_torque <= 0.3);
  if (mocap) CHECK(f.sigma_f <= 1.0);
}

template <class Filter>
void run_one(const char* filter, const SimVehicle& v, const StateSensorParams& sensor, double rate) {
  const Figures f = v.rotors() == 6 ? step_run<Filter, 6>(v, sensor, rate, 1) : step_run<Filter, 4>(v, sensor, rate, 1);
  check(filter, v, sensor, rate, f);
}

// full: every vehicle × grade × rate; otherwise every vehicle × grade at 100 Hz.
template <class Filter>
void run_matrix(const char* filter, bool full) {
  int count = 0;
  const SimVehicle* vehicles = gust_test::test_vehicles(&count);
  print_header(filter);
  for (int k = 0; k < count; ++k)
    for (const StateSensorParams& sensor : {StateSensorParams::mocap(), StateSensorParams::gps()})
      for (double rate : {50.0, 100.0, 200.0}) {
        if (!full && rate != 100.0) continue;
        run_one<Filter>(filter, vehicles[k], sensor, rate);
      }
}

}  // namespace

TEST_CASE("issue 11: default EKF, force and torque t90 and force sigma on quads and hexas of 0.5-3 kg at 50-200 Hz",
          "[sim][estimation][issue11][scaling]") {
  run_matrix<gust::DisturbanceEkf<double>>("EKF", true);
}

TEST_CASE("issue 11: default UKF, the same bars on every vehicle and grade at 100 Hz",
          "[sim][estimation][issue11][scaling]") {
  run_matrix<gust::DisturbanceUkf<double>>("UKF", false);
}

TEST_CASE("issue 11 soak: default UKF, the full vehicle x grade x rate matrix", "[sim][estimation][issue11][.soak]") {
  run_matrix<gust::DisturbanceUkf<double>>("UKF", true);
}
