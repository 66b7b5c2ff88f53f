// The estimator side of gust_replay and gust_tune (replay_run.hpp): the front ends of 4 and 6
// rotors with the EKF and the UKF, instantiated here once.
#include "replay/replay_run.hpp"

#include <cmath>

#include <Eigen/Cholesky>

#include "gust/estimation/disturbance_ekf.hpp"
#include "gust/estimation/disturbance_estimator.hpp"
#include "gust/estimation/disturbance_ukf.hpp"

namespace gust_examples {

namespace {

template <class Filter, int N>
ReplayOutput run(const gust::io::ReplayLog& log, const ReplayJob& job, const gust::VehicleParams<double, N>& vehicle) {
  ReplayOutput out;
  gust::DisturbanceEstimator<Filter, N> est(vehicle, job.tuning, job.front_end);
  if (!est.configured()) {
    out.error = std::string(est.validation().message());
    return out;
  }
  out.rows.reserve(log.pos_vel.size());
  out.summary = gust::io::replay(
      log, est, job.options, [&](const gust::io::ReplayRow& r) { out.rows.push_back(r); },
      [&](double f) {
        if (job.progress) job.progress(f);
      });
  return out;
}

// The components of z present in its mask, minus the prior x⁻ (angles wrapped), and R.
double wrap(double a) { return std::remainder(a, 2.0 * M_PI); }

template <int N>
Likelihood likelihood(const gust::io::ReplayLog& log, const ReplayJob& job, const gust::VehicleParams<double, N>& vehicle) {
  using Est = gust::DisturbanceEstimator<gust::DisturbanceEkf<double>, N>;
  Likelihood L;
  gust::DisturbanceFilterConfig<double> tuning = job.tuning;
  tuning.gate_pos = tuning.gate_vel = tuning.gate_att = tuning.gate_rate = -1.0;
  tuning.gate_reset_count = 0;
  Est est(vehicle, tuning, job.front_end);
  if (!est.configured()) return L;
  const auto& c = est.filter().config();
  Eigen::Matrix<double, 12, 1> r;
  r << c.meas_sigma_pos.cwiseAbs2(), c.meas_sigma_vel.cwiseAbs2(), c.meas_sigma_att.cwiseAbs2(),
      c.meas_sigma_rate.cwiseAbs2();
  std::array<double, 4> nis{};
  std::array<std::size_t, 4> count{};
  const double max_step = static_cast<double>(job.front_end.max_step);
  const auto before = [&](double t, const gust::VehicleMeasurement<double>& z) {
    if (!est.filter().initialized() || !(t > est.time())) return;
    Est pre = est;  // the prior as the front end will predict it, on a copy
    double left = t - est.time();
    for (int k = 0; k < job.front_end.max_substeps && left > 0.0; ++k) {
      const double h = std::min(left, max_step);
      pre.filter().predict(pre.held_input(), h);
      left -= h;
      if (left < max_step * 1e-6) break;
    }
    const auto& x = pre.filter().state();
    const auto& P = pre.filter().covariance();
    Eigen::Matrix<double, 12, 1> zz;
    zz << z.p_W, z.v_W, z.euler(), z.omega_B;
    int idx[12], n = 0;
    for (int i = 0; i < 12; ++i)
      if (gust::mask_has(z.mask, i) && std::isfinite(zz(i))) idx[n++] = i;
    if (n == 0) return;
    Eigen::VectorXd nu(n);
    Eigen::MatrixXd S(n, n);
    for (int a = 0; a < n; ++a) {
      nu(a) = zz(idx[a]) - x(idx[a]);
      if (idx[a] >= 6 && idx[a] < 9) nu(a) = wrap(nu(a));
      for (int b = 0; b < n; ++b) S(a, b) = P(idx[a], idx[b]);
      S(a, a) += r(idx[a]);
    }
    const Eigen::LLT<Eigen::MatrixXd> llt(S);
    if (llt.info() != Eigen::Success) return;
    const Eigen::VectorXd y = llt.matrixL().solve(nu);
    double logdet = 0.0;
    for (int a = 0; a < n; ++a) logdet += 2.0 * std::log(llt.matrixL()(a, a));
    L.log_likelihood += -0.5 * (y.squaredNorm() + logdet + n * std::log(2.0 * M_PI));
    ++L.steps;
    // NIS per degree of freedom of each group, from its own block.
    for (int g = 0; g < 4; ++g) {
      int m = 0, sel[3];
      for (int a = 0; a < n; ++a)
        if (idx[a] / 3 == g) sel[m++] = a;
      if (m == 0) continue;
      Eigen::MatrixXd Sg(m, m);
      Eigen::VectorXd ng(m);
      for (int a = 0; a < m; ++a) {
        ng(a) = nu(sel[a]);
        for (int b = 0; b < m; ++b) Sg(a, b) = S(sel[a], sel[b]);
      }
      nis[static_cast<std::size_t>(g)] += ng.dot(Sg.llt().solve(ng)) / m;
      ++count[static_cast<std::size_t>(g)];
    }
  };
  gust::io::replay(log, est, job.options, [](const gust::io::ReplayRow&) {}, [](double) {}, before);
  for (int g = 0; g < 4; ++g)
    L.nis_mean[static_cast<std::size_t>(g)] = count[static_cast<std::size_t>(g)]
                                                  ? nis[static_cast<std::size_t>(g)] / count[static_cast<std::size_t>(g)]
                                                  : 0.0;
  L.ok = L.steps > 0;
  return L;
}

}  // namespace

ReplayOutput run_replay(const gust::io::ReplayLog& log, const ReplayJob& job) {
  const bool ukf = job.filter == "ukf";
  if (job.vehicle.rotors == 6)
    return ukf ? run<gust::DisturbanceUkf<double>, 6>(log, job, job.vehicle.hexa)
               : run<gust::DisturbanceEkf<double>, 6>(log, job, job.vehicle.hexa);
  return ukf ? run<gust::DisturbanceUkf<double>, 4>(log, job, job.vehicle.quad)
             : run<gust::DisturbanceEkf<double>, 4>(log, job, job.vehicle.quad);
}

Likelihood innovation_likelihood(const gust::io::ReplayLog& log, const ReplayJob& job) {
  return job.vehicle.rotors == 6 ? likelihood<6>(log, job, job.vehicle.hexa) : likelihood<4>(log, job, job.vehicle.quad);
}

}  // namespace gust_examples
