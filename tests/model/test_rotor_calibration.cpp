// Tests of gust/model/rotor_calibration.hpp: recovery of known coefficients from noisy
// synthetic samples within bounds derived from the parameter covariance, calibration of that
// covariance (Monte Carlo), residual RMS ≈ noise level, steady-state extraction of step logs,
// the monotonicity-constrained fit, and the fit on the real RCbenchmark sample.
#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "gust/model/rotor_calibration.hpp"
#include "gust/model/rotor_map_io.hpp"
#include "mixer_fixtures.hpp"
#include "gust/model/thrust_stand_csv.hpp"

template gust::RotorFit<float> gust::fit_rotor_map<float>(const std::vector<gust::RotorSample>&,
                                                         const gust::CalibrationOptions&);

namespace {

// The calibration recovers the same map the mixer tests use (torque not ∝ thrust).
gust::RotorMap<double> truth_map() { return nonlinear_map(); }

Eigen::Matrix<double, 6, 1> thrust_theta(const gust::RotorMap<double>& m) {
  Eigen::Matrix<double, 6, 1> t;
  t << m.a(0), m.b(0), m.a(1), m.b(1), m.a(2), m.b(2);
  return t;
}
Eigen::Matrix<double, 6, 1> torque_theta(const gust::RotorMap<double>& m) {
  Eigen::Matrix<double, 6, 1> t;
  t << m.c(0), m.d(0), m.c(1), m.d(1), m.c(2), m.d(2);
  return t;
}

std::vector<gust::RotorSample> random_samples(const gust::RotorMap<double>& m, int n,
                                              double sigma_f, double sigma_eta, unsigned seed,
                                              double v_lo = 10.5, double v_hi = 12.6) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0), V(v_lo, v_hi);
  std::normal_distribution<double> nf(0.0, sigma_f), ne(0.0, sigma_eta);
  std::vector<gust::RotorSample> s(static_cast<std::size_t>(n));
  for (auto& x : s) {
    x.command = U(rng);
    x.voltage = V(rng);
    x.thrust_N = m.thrust(x.command, x.voltage) + nf(rng);
    x.torque_Nm = m.torque(x.command, x.voltage) + ne(rng);
  }
  return s;
}

// σ² (XᵀX)⁻¹ computed here independently of the library (normal equations + LDLT).
Eigen::Matrix<double, 6, 6> analytic_covariance(const std::vector<gust::RotorSample>& s,
                                                double sigma) {
  Eigen::Matrix<double, 6, 6> XtX = Eigen::Matrix<double, 6, 6>::Zero();
  for (const auto& x : s) {
    Eigen::Matrix<double, 6, 1> phi;
    const double u = x.command, V = x.voltage;
    phi << 1, V, u, u * V, u * u, u * u * V;
    XtX += phi * phi.transpose();
  }
  const Eigen::Matrix<double, 6, 6> I = Eigen::Matrix<double, 6, 6>::Identity();
  return sigma * sigma * XtX.ldlt().solve(I);
}

double ssr(const gust::RotorMap<double>& m, const std::vector<gust::RotorSample>& s) {
  double r = 0;
  for (const auto& x : s) {
    const double e = x.thrust_N - m.thrust(x.command, x.voltage);
    r += e * e;
  }
  return r;
}

}  // namespace

TEST_CASE("calibration recovers known coefficients within k-sigma of its covariance",
          "[model][calibration]") {
  const gust::RotorMap<double> truth = truth_map();
  const double sigma_f = 0.02, sigma_eta = 2e-4;
  const int n = 2000;
  const auto samples = random_samples(truth, n, sigma_f, sigma_eta, 42);
  const gust::RotorFit<double> fit = gust::fit_rotor_map(samples);

  REQUIRE(fit.voltage_terms_fitted);
  REQUIRE(fit.torque_fitted);
  REQUIRE(fit.active_monotonic_constraints == 0);
  REQUIRE(fit.used_samples.size() == static_cast<std::size_t>(n));
  REQUIRE(fit.thrust.n == static_cast<std::size_t>(n));
  REQUIRE(fit.map.validate().ok());

  const Eigen::Matrix<double, 6, 1> th_hat = thrust_theta(fit.map), th = thrust_theta(truth);
  const Eigen::Matrix<double, 6, 1> tq_hat = torque_theta(fit.map), tq = torque_theta(truth);
  const Eigen::Matrix<double, 6, 6> cov_f = analytic_covariance(samples, sigma_f);
  const Eigen::Matrix<double, 6, 6> cov_e = analytic_covariance(samples, sigma_eta);
  for (int j = 0; j < 6; ++j) {
    const double sd_f = std::sqrt(fit.thrust_covariance(j, j));
    const double sd_e = std::sqrt(fit.torque_covariance(j, j));
    INFO("coefficient " << j << ": thrust " << th_hat(j) << " vs " << th(j) << " (sd " << sd_f
                        << "), torque " << tq_hat(j) << " vs " << tq(j) << " (sd " << sd_e << ")");
    // The reported covariance is σ̂² (XᵀX)⁻¹: within a few % of the true-σ covariance.
    REQUIRE(sd_f / std::sqrt(cov_f(j, j)) == Approx(1.0).margin(0.08));
    REQUIRE(sd_e / std::sqrt(cov_e(j, j)) == Approx(1.0).margin(0.08));
    REQUIRE(std::abs(th_hat(j) - th(j)) <= 5.0 * sd_f);
    REQUIRE(std::abs(tq_hat(j) - tq(j)) <= 5.0 * sd_e);
  }
  // Residual RMS ≈ σ: rms²·n/σ² ~ χ²(n − 6), relative sd of the rms ≈ 1/sqrt(2n) = 1.6 %.
  const double band = 5.0 / std::sqrt(2.0 * n);
  REQUIRE(fit.thrust.rms / sigma_f == Approx(1.0).margin(band));
  REQUIRE(fit.torque.rms / sigma_eta == Approx(1.0).margin(band));
  REQUIRE(fit.thrust.sigma >= fit.thrust.rms);
  REQUIRE(fit.thrust.max_abs >= fit.thrust.rms);
  REQUIRE(fit.thrust.r_squared > 0.99);
}

TEST_CASE("calibration returns a float map", "[model][calibration][float]") {
  const auto s = random_samples(truth_map(), 500, 0.01, 1e-4, 9);
  const gust::RotorFit<float> fit = gust::fit_rotor_map<float>(s);
  REQUIRE(fit.map.validate().ok());
  REQUIRE(fit.map.thrust(0.5f, 11.5f) == Approx(truth_map().thrust(0.5, 11.5)).epsilon(0.01));
}

TEST_CASE("calibration covariance is calibrated (Monte Carlo z-scores)", "[model][calibration]") {
  const gust::RotorMap<double> truth = truth_map();
  const Eigen::Matrix<double, 6, 1> th = thrust_theta(truth);
  const int reps = 400, n = 300;
  double sum_z2 = 0;
  int count = 0, beyond2 = 0;
  for (int r = 0; r < reps; ++r) {
    const auto s = random_samples(truth, n, 0.03, 3e-4, 1000u + static_cast<unsigned>(r));
    const auto fit = gust::fit_rotor_map(s);
    const Eigen::Matrix<double, 6, 1> th_hat = thrust_theta(fit.map);
    for (int j = 0; j < 6; ++j) {
      const double z = (th_hat(j) - th(j)) / std::sqrt(fit.thrust_covariance(j, j));
      sum_z2 += z * z;
      beyond2 += std::abs(z) > 2.0;
      ++count;
    }
  }
  const double z_rms = std::sqrt(sum_z2 / count);
  const double frac2 = static_cast<double>(beyond2) / count;
  INFO("z rms " << z_rms << ", fraction |z| > 2: " << frac2);
  // The six coefficients of one fit are strongly correlated, so the effective number of
  // independent z-scores is ~reps: sd(z_rms) ≈ 1/sqrt(2 reps) = 0.035.
  REQUIRE(z_rms == Approx(1.0).margin(0.1));
  REQUIRE(frac2 > 0.015);
  REQUIRE(frac2 < 0.08);
}

TEST_CASE("calibration drops unidentifiable voltage terms and rejects degenerate data",
          "[model][calibration]") {
  const gust::RotorMap<double> truth = truth_map();
  auto s = random_samples(truth, 500, 0.01, 1e-4, 3, 11.7, 11.7);
  const auto fit = gust::fit_rotor_map(s);
  REQUIRE_FALSE(fit.voltage_terms_fitted);
  REQUIRE(fit.map.b.isZero());
  REQUIRE(fit.map.d.isZero());
  REQUIRE(fit.map.voltage_min == 11.7);
  REQUIRE(fit.map.voltage_max == 11.7);
  REQUIRE(fit.map.validate().ok());
  for (int j = 0; j < 3; ++j) {
    const double sd = std::sqrt(fit.thrust_covariance(2 * j, 2 * j));
    REQUIRE(std::abs(fit.map.a(j) - (truth.a(j) + truth.b(j) * 11.7)) <= 5 * sd);
  }

  gust::CalibrationOptions always;
  always.voltage_terms = gust::VoltageTerms::kFit;
  REQUIRE_THROWS_WITH(gust::fit_rotor_map(s, always), Catch::Contains("rank deficient"));

  // A single command cannot determine a quadratic.
  for (auto& x : s) x.command = 0.5;
  REQUIRE_THROWS_WITH(gust::fit_rotor_map(s), Catch::Contains("rank deficient"));
  REQUIRE_THROWS_WITH(gust::fit_rotor_map(std::vector<gust::RotorSample>(3)),
                      Catch::Contains("at least 4 usable samples"));

  gust::CalibrationOptions bad;
  bad.command_min = 0.9;
  bad.command_max = 0.1;
  REQUIRE_THROWS_WITH(gust::fit_rotor_map(s, bad),
                      Catch::Contains("calibration.command_min must be < calibration.command_max"));
}

TEST_CASE("command range restricts the samples used", "[model][calibration]") {
  const auto s = random_samples(truth_map(), 1000, 0.01, 1e-4, 5);
  gust::CalibrationOptions o;
  o.command_min = 0.2;
  o.command_max = 0.7;
  const auto fit = gust::fit_rotor_map(s, o);
  for (const std::size_t k : fit.used_samples) {
    REQUIRE(s[k].command >= 0.2);
    REQUIRE(s[k].command <= 0.7);
  }
  std::size_t inside = 0;
  for (const auto& x : s) inside += x.command >= 0.2 && x.command <= 0.7;
  REQUIRE(fit.used_samples.size() == inside);
  REQUIRE(fit.command_min_used >= 0.2);
  REQUIRE(fit.command_max_used <= 0.7);
}

namespace {
// A step test at 64 Hz (exact binary time steps): each command held `hold` s, thrust and
// torque following the steady-state map through a first-order lag, the voltage sagging with
// the load and falling with time (discharge).
std::vector<gust::RotorSample> step_log(const gust::RotorMap<double>& m, double hold, double tau,
                                        double sigma_f, unsigned seed, bool with_time) {
  std::vector<double> steps;
  for (int k = 1; k <= 9; ++k) steps.push_back(0.1 * k);
  for (int k = 8; k >= 1; --k) steps.push_back(0.1 * k + 0.05);
  std::mt19937 rng(seed);
  std::normal_distribution<double> nf(0.0, sigma_f), ne(0.0, sigma_f * 0.01);
  const double dt = 1.0 / 64.0;
  const int per_step = static_cast<int>(hold / dt);
  std::vector<gust::RotorSample> out;
  double f = m.thrust(0.0, 12.5), eta = m.torque(0.0, 12.5);
  int k = 0;
  const double total = static_cast<double>(steps.size()) * hold;
  for (const double u : steps) {
    for (int i = 0; i < per_step; ++i, ++k) {
      const double t = k * dt;
      const double V = 12.6 - 1.6 * t / total - 0.5 * u;
      f += dt / tau * (m.thrust(u, V) - f);
      eta += dt / tau * (m.torque(u, V) - eta);
      gust::RotorSample s;
      s.time_s = with_time ? t : std::numeric_limits<double>::quiet_NaN();
      s.command = u;
      s.voltage = V;
      s.thrust_N = f + nf(rng);
      s.torque_Nm = eta + ne(rng);
      out.push_back(s);
    }
  }
  return out;
}
}  // namespace

TEST_CASE("steady-state extraction drops transients and recovers the map",
          "[model][calibration]") {
  const gust::RotorMap<double> truth = truth_map();
  const double sigma_f = 0.01;
  for (const bool with_time : {true, false}) {
    const auto log = step_log(truth, 1.0, 0.05, sigma_f, 11, with_time);
    gust::CalibrationOptions o;
    o.steady_state = true;
    o.steady_state_options.settle_time_s = 0.3;   // 0.3 s at 64 Hz: samples 0..19 dropped
    o.steady_state_options.settle_samples = 20;   // the same when there is no time column
    const auto fit = gust::fit_rotor_map(log, o);
    REQUIRE(fit.plateaus.size() == 17);
    for (const auto& p : fit.plateaus) {
      REQUIRE(p.begin - p.segment_begin == 20);
      REQUIRE(p.end - p.begin == 44);
      REQUIRE(p.end == p.segment_end);
      REQUIRE(p.thrust_std == Approx(sigma_f).epsilon(0.5));
    }
    REQUIRE(fit.used_samples.size() == 17u * 44u);
    for (const std::size_t k : fit.used_samples) REQUIRE(k % 64 >= 20);

    const auto th_hat = thrust_theta(fit.map), th = thrust_theta(truth);
    for (int j = 0; j < 6; ++j) {
      const double sd = std::sqrt(fit.thrust_covariance(j, j));
      INFO("coefficient " << j << " " << th_hat(j) << " vs " << th(j) << " sd " << sd);
      REQUIRE(std::abs(th_hat(j) - th(j)) <= 5.0 * sd);
    }
    // Plateau means carry noise σ/sqrt(44) plus a negligible transient tail.
    REQUIRE(fit.thrust.rms < 3.0 * sigma_f / std::sqrt(44.0));

    // Fitting every sample instead mixes the transients in: the residual is far above the noise.
    const auto all = gust::fit_rotor_map(log);
    INFO("all-sample RMS " << all.thrust.rms << " N vs noise " << sigma_f << " N");
    REQUIRE(all.thrust.rms > 2.0 * sigma_f);
  }
}

TEST_CASE("steady-state extraction finds no plateau in a ramp", "[model][calibration]") {
  std::vector<gust::RotorSample> ramp;
  for (int k = 0; k <= 2000; ++k) {
    gust::RotorSample s;
    s.time_s = 0.0235 * k;
    s.command = k / 2000.0;
    s.voltage = 4.0 - 0.7 * s.command;
    s.thrust_N = 0.3 * s.command * s.command;
    ramp.push_back(s);
  }
  REQUIRE(gust::extract_steady_state(ramp).empty());
  gust::CalibrationOptions o;
  o.steady_state = true;
  REQUIRE_THROWS_WITH(gust::fit_rotor_map(ramp, o), Catch::Contains("ramp"));
}

TEST_CASE("monotonic fit is the constrained least-squares optimum", "[model][calibration]") {
  // Thrust that peaks at u = 0.83 and falls after (an ESC or battery limit): the plain
  // least-squares quadratic is then not invertible.
  gust::RotorMap<double> peak;
  peak.a << 0.0, 2.0, -1.2;
  peak.c << 0.0, 0.0, 0.02;
  peak.voltage_min = 10.5;
  peak.voltage_max = 12.6;
  const auto s = random_samples(peak, 800, 0.01, 1e-4, 21);
  for (const auto& x : s) REQUIRE(std::isfinite(x.thrust_N));

  gust::CalibrationOptions plain;
  plain.monotonic = false;
  const auto free_fit = gust::fit_rotor_map(s, plain);
  REQUIRE_FALSE(free_fit.map.validate().ok());

  const auto fit = gust::fit_rotor_map(s);
  REQUIRE(fit.map.validate().ok());
  REQUIRE(fit.active_monotonic_constraints >= 1);
  for (const double u : {0.0, 1.0})
    for (const double V : {fit.map.voltage_min, fit.map.voltage_max})
      REQUIRE(fit.map.dthrust_du(u, V) >= fit.min_slope * (1 - 1e-9));
  REQUIRE(fit.thrust.rms >= free_fit.thrust.rms);

  // Optimality: no small feasible perturbation of the coefficients lowers the SSR.
  const double best = ssr(fit.map, s);
  std::mt19937 rng(5);
  std::normal_distribution<double> N01(0.0, 1.0);
  int tried = 0;
  for (int k = 0; k < 2000 && tried < 200; ++k) {
    gust::RotorMap<double> m = fit.map;
    for (int j = 0; j < 3; ++j) {
      m.a(j) += 1e-3 * N01(rng);
      m.b(j) += 1e-4 * N01(rng);
    }
    bool feasible = true;
    for (const double u : {0.0, 1.0})
      for (const double V : {m.voltage_min, m.voltage_max})
        feasible = feasible && m.dthrust_du(u, V) >= fit.min_slope;
    if (!feasible) continue;
    ++tried;
    REQUIRE(ssr(m, s) >= best * (1 - 1e-12));
  }
  REQUIRE(tried >= 50);
}

TEST_CASE("real RCbenchmark sample: residual reported, fitted thrust monotonic",
          "[model][calibration][data]") {
  const std::string path = std::string(GUST_TEST_DATA_DIR) + "/thrust-stand/rcbenchmark-steps-1s.csv";
  const gust::ThrustStandLog log = gust::read_thrust_stand_csv_file(path);
  REQUIRE(log.samples.size() == 2001);

  // The log is a ramp (0.5 µs per sample), not a step test: nothing settles.
  REQUIRE(gust::extract_steady_state(log.samples).empty());

  auto noise_sd = [&](double u_max) {  // model-free: successive differences along the ramp
    double s2 = 0;
    int n = 0;
    for (std::size_t k = 1; k < log.samples.size(); ++k) {
      if (log.samples[k].command > u_max) break;
      const double d = log.samples[k].thrust_N - log.samples[k - 1].thrust_N;
      s2 += d * d;
      ++n;
    }
    return std::sqrt(s2 / (2.0 * n));
  };
  auto check_monotonic = [&](const gust::RotorFit<double>& fit) {
    const auto& m = fit.map;
    double min_slope = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= 400; ++i)
      for (int j = 0; j <= 20; ++j) {
        const double u = fit.command_min_used + (fit.command_max_used - fit.command_min_used) * i / 400.0;
        const double V = m.voltage_min + (m.voltage_max - m.voltage_min) * j / 20.0;
        min_slope = std::min(min_slope, m.dthrust_du(u, V));
      }
    for (const std::size_t k : fit.used_samples)
      min_slope = std::min(min_slope, m.dthrust_du(log.samples[k].command, log.samples[k].voltage));
    return min_slope;
  };

  // 1) Every sample, the whole command range.
  const auto full = gust::fit_rotor_map(log.samples);
  const double full_slope = check_monotonic(full);
  // 2) Up to 1800 µs, before the thrust collapses (the 1S battery sags to ~3.3 V there).
  gust::CalibrationOptions upto;
  upto.command_max = 0.8;
  const auto part = gust::fit_rotor_map(log.samples, upto);
  const double part_slope = check_monotonic(part);
  const double sd_part = noise_sd(0.8);
  gust::CalibrationOptions plain;
  plain.monotonic = false;
  const auto free_full = gust::fit_rotor_map(log.samples, plain);

  std::cout << "[real sample] full range: thrust RMS " << full.thrust.rms << " N, max |r| "
            << full.thrust.max_abs << " N, R^2 " << full.thrust.r_squared << ", n "
            << full.thrust.n << ", active constraints " << full.active_monotonic_constraints
            << ", min dthrust/du " << full_slope << " N (unconstrained RMS " << free_full.thrust.rms
            << " N, not monotonic)\n"
            << "[real sample] u <= 0.8: thrust RMS " << part.thrust.rms << " N, max |r| "
            << part.thrust.max_abs << " N, R^2 " << part.thrust.r_squared << ", n "
            << part.thrust.n << ", noise sd (successive differences) " << sd_part
            << " N, min dthrust/du " << part_slope << " N; torque RMS " << part.torque.rms
            << " N m, R^2 " << part.torque.r_squared << "\n";
  INFO("full RMS " << full.thrust.rms << ", partial RMS " << part.thrust.rms << ", noise " << sd_part);

  REQUIRE(full.map.validate().ok());
  REQUIRE(full_slope > 0.0);
  // Fitted on u <= 0.8, the map is constrained and validated there (a vehicle using it must
  // keep command_max <= 0.8, or fit the range it flies).
  INFO(part.map.validate_on(0.0, 0.8).message());
  REQUIRE(part.map.validate_on(0.0, 0.8).ok());
  REQUIRE(part_slope > 0.0);
  // Before the collapse the quadratic explains the data down to the noise level...
  REQUIRE(part.thrust.rms < 2.0 * sd_part);
  REQUIRE(part.thrust.r_squared > 0.99);
  // ...and the plain least-squares fit over the whole range is not invertible (the data fall).
  REQUIRE_FALSE(free_full.map.validate().ok());
  REQUIRE(full.thrust.rms > part.thrust.rms);
}

TEST_CASE("a 6S stand idling at 1400 us is fitted on its command range, not on 0 to 1",
          "[model][calibration][regression]") {
  const gust::RotorMap<double> truth = six_s_idle_map();
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> U(0.4, 1.0), V(21.0, 25.2);
  std::normal_distribution<double> nf(0.0, 0.05), ne(0.0, 1e-3);
  std::vector<gust::RotorSample> s(1500);
  for (auto& x : s) {
    x.command = U(rng);
    x.voltage = V(rng);
    x.thrust_N = truth.thrust(x.command, x.voltage) + nf(rng);
    x.torque_Nm = truth.torque(x.command, x.voltage) + ne(rng);
  }
  gust::CalibrationOptions idle;
  idle.command_min = 0.4;
  const auto fit = gust::fit_rotor_map(s, idle);
  INFO(fit.map.validate_on(0.4, 1.0).message());
  REQUIRE(fit.map.validate_on(0.4, 1.0).ok());
  REQUIRE(fit.active_monotonic_constraints == 0);
  REQUIRE(fit.map.torque_known);
  REQUIRE_FALSE(fit.torque_rejected);
  const auto th_hat = thrust_theta(fit.map), th = thrust_theta(truth);
  for (int j = 0; j < 6; ++j) REQUIRE(std::abs(th_hat(j) - th(j)) <= 5.0 * std::sqrt(fit.thrust_covariance(j, j)));
  // What gust_fit_rotor_map writes for it is what the vehicle (and so the mixer) accepts.
  std::stringstream file;
  gust::write_rotor_map(file, fit.map);
  const auto written = gust::read_rotor_map(file, "6s.map");
  INFO(six_s_quad(written).validate().message());
  REQUIRE(six_s_quad(written).validate().ok());

  // Constrained on [0, 1] instead, as before: the unmeasured corner u = 0 bends the fit away
  // from the data, and the torque, negative at u = 0 above 25 V, is rejected there.
  const auto whole = gust::fit_rotor_map(s);
  auto worst_error = [&](const gust::RotorMap<double>& m) {  // against the truth, where the stand measured
    double e = 0;
    for (int i = 0; i <= 60; ++i)
      for (int j = 0; j <= 10; ++j) {
        const double u = 0.4 + 0.01 * i, v = 21.0 + 0.42 * j;
        e = std::max(e, std::abs(m.thrust(u, v) - truth.thrust(u, v)));
      }
    return e;
  };
  const double e_range = worst_error(fit.map), e_whole = worst_error(whole.map);
  std::cout << "[6S idle] worst thrust error on the measured range: " << e_range << " N fitted on [0.4, 1], "
            << e_whole << " N constrained on [0, 1]\n";
  REQUIRE(whole.active_monotonic_constraints >= 1);
  REQUIRE(e_whole > 2.0 * e_range);
  REQUIRE(whole.torque_rejected);
}

TEST_CASE("a torque fit that goes negative on the command range is disabled, the thrust kept",
          "[model][calibration]") {
  const gust::RotorMap<double> truth = truth_map();
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> U(0.0, 1.0), V(10.5, 12.6);
  std::normal_distribution<double> nf(0.0, 0.01);
  std::vector<gust::RotorSample> s(800);
  for (auto& x : s) {
    x.command = U(rng);
    x.voltage = V(rng);
    x.thrust_N = truth.thrust(x.command, x.voltage) + nf(rng);
    // Torque logged only above u = 0.4 and exactly linear there: its fit extrapolates to
    // −0.006 N·m at u = 0.
    x.torque_Nm = x.command >= 0.4 ? 0.03 * x.command - 0.006 : std::numeric_limits<double>::quiet_NaN();
  }
  const auto fit = gust::fit_rotor_map(s);
  REQUIRE(fit.torque_fitted);
  REQUIRE(fit.torque_rejected);
  REQUIRE_FALSE(fit.map.torque_known);
  INFO(fit.torque_rejection);
  REQUIRE(fit.torque_rejection.find("rotor_map.torque must be >= 0 on the command range [0, 1]") == 0);
  REQUIRE(fit.fitted_c(0) == Approx(-0.006).margin(1e-9));
  REQUIRE(fit.map.validate().ok());
  bool noted = false;
  for (const auto& n : fit.notes) noted = noted || n.find("torque model disabled") == 0;
  REQUIRE(noted);
  // The thrust is the same as without any torque.
  gust::CalibrationOptions no_torque;
  no_torque.fit_torque = false;
  const auto thrust_only = gust::fit_rotor_map(s, no_torque);
  REQUIRE(thrust_only.map.a == fit.map.a);
  REQUIRE(thrust_only.map.b == fit.map.b);
  REQUIRE_FALSE(thrust_only.map.torque_known);
  REQUIRE_FALSE(thrust_only.torque_fitted);
  REQUIRE_FALSE(thrust_only.torque_rejected);
  // Restricted to where the torque was measured, it is kept.
  gust::CalibrationOptions measured;
  measured.command_min = 0.4;
  const auto kept = gust::fit_rotor_map(s, measured);
  REQUIRE_FALSE(kept.torque_rejected);
  REQUIRE(kept.map.torque_known);
  REQUIRE(kept.map.validate_on(0.4, 1.0).ok());
}

TEST_CASE("calibration without torque samples gives a map without a torque model", "[model][calibration]") {
  auto s = random_samples(truth_map(), 300, 0.01, 1e-4, 13);
  for (auto& x : s) x.torque_Nm = std::numeric_limits<double>::quiet_NaN();
  const auto fit = gust::fit_rotor_map(s);
  REQUIRE_FALSE(fit.torque_fitted);
  REQUIRE_FALSE(fit.map.torque_known);
  REQUIRE(fit.map.validate().ok());
  const auto fit_f = gust::fit_rotor_map<float>(s);
  REQUIRE_FALSE(fit_f.map.torque_known);
  // Such maps make a vehicle whose yaw torque is unknown, not one that cannot yaw.
  REQUIRE(gust::quad_x(1.0, 0.2, kInertia, fit.map, 11.1).validate().ok());
}
