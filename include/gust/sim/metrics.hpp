// Needs C++ exceptions (offline code: simulator); #errors without them.
// Figures of merit computed from a scenario trace, shared by the tests, the examples and the
// benchmarks so every number in the docs is computed one way: tracking errors (maximum
// horizontal deviation from the reference as in the paper's Table I, vertical error as in its
// Fig. 11), step-response figures (10–90 % rise time, overshoot, non-monotonic dip), and the
// t90 rise time and steady-state spread of a disturbance estimate after a step (Fig. 6).
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include "gust/core/exceptions.hpp"
#include "gust/sim/scenario.hpp"

namespace gust::sim {

struct TimeWindow {
  double t0 = -std::numeric_limits<double>::infinity();
  double t1 = std::numeric_limits<double>::infinity();
  bool contains(double t) const noexcept { return t >= t0 && t <= t1; }
};

/// max over the window of |(p − p_ref)_xy| (truth), skipping samples on the ground.
template <int N>
double max_horizontal_deviation(const std::vector<TraceRow<N>>& trace, TimeWindow w = {}) {
  double m = 0.0;
  for (const auto& r : trace)
    if (w.contains(r.t) && !r.on_ground)
      m = std::max(m, (r.truth.p_W - r.reference.p_W).template head<2>().norm());
  return m;
}

/// max over the window of |cross-track error| (perpendicular to the path tangent, truth).
template <int N>
double max_cross_track(const std::vector<TraceRow<N>>& trace, TimeWindow w = {}) {
  double m = 0.0;
  for (const auto& r : trace)
    if (w.contains(r.t) && !r.on_ground) m = std::max(m, r.cross_track.norm());
  return m;
}

/// Extremes of the vertical error p_z − p_z,ref (truth) over the window: {min, max}.
template <int N>
std::pair<double, double> vertical_error_range(const std::vector<TraceRow<N>>& trace, TimeWindow w = {}) {
  double lo = 0.0, hi = 0.0;
  for (const auto& r : trace)
    if (w.contains(r.t)) {
      const double e = r.truth.p_W.z() - r.reference.p_W.z();
      lo = std::min(lo, e);
      hi = std::max(hi, e);
    }
  return {lo, hi};
}

struct StepFigures {
  double rise_time = NAN;   ///< 10 % → 90 % of the step [s]
  double t90 = NAN;         ///< from the step to 90 % [s]
  double overshoot = 0.0;   ///< max excursion past the target, fraction of the step
  double dip = 0.0;         ///< largest fall back after first reaching 90 %, fraction of the step
  double settling_2pct = NAN;  ///< last time outside ±2 % of the target, after the step [s]
};

/// Step figures of the truth position along `axis` (0 = x, 1 = y, 2 = z) for a step of `size`
/// at `t_step`, measured from the position at t_step.
template <int N>
StepFigures step_figures(const std::vector<TraceRow<N>>& trace, int axis, double t_step, double size) {
  StepFigures f;
  double p0 = NAN, t10 = NAN, run_max = -std::numeric_limits<double>::infinity(), last_out = t_step;
  for (const auto& r : trace) {
    if (r.t < t_step) {
      p0 = r.truth.p_W(axis);
      continue;
    }
    if (std::isnan(p0)) p0 = r.truth.p_W(axis);
    const double y = (r.truth.p_W(axis) - p0) / size;
    if (std::isnan(t10) && y >= 0.1) t10 = r.t;
    if (std::isnan(f.t90) && y >= 0.9) f.t90 = r.t - t_step;
    f.overshoot = std::max(f.overshoot, y - 1.0);
    run_max = std::max(run_max, y);
    if (!std::isnan(f.t90)) f.dip = std::max(f.dip, run_max - y);
    if (std::abs(y - 1.0) > 0.02) last_out = r.t;
  }
  if (!std::isnan(t10) && !std::isnan(f.t90)) f.rise_time = f.t90 + t_step - t10;
  f.settling_2pct = last_out - t_step;
  return f;
}

struct EstimateStepFigures {
  double t90 = NAN;        ///< time after the step until the estimate first covers 90 % of it [s]
  double final_error = NAN;  ///< mean(estimate − truth) over the steady window
  double sigma = NAN;        ///< standard deviation of the estimate over the steady window
};

/// For a scalar signal extracted from each row (estimate and truth), the t90 rise time after a
/// step at t_step (90 % of the truth's change), and the steady-state mean error and spread over
/// [t_step + steady_from, end].
template <int N>
EstimateStepFigures estimate_step_figures(const std::vector<TraceRow<N>>& trace, double t_step, double steady_from,
                                          const std::function<double(const TraceRow<N>&)>& estimate,
                                          const std::function<double(const TraceRow<N>&)>& truth,
                                          double pre_window = 1.0) {
  EstimateStepFigures f;
  double e_before = 0.0, tr_before = 0.0, tr_after = 0.0;
  int n_before = 0;
  for (const auto& r : trace)
    if (r.t >= t_step - pre_window && r.t < t_step) {
      e_before += estimate(r);
      tr_before += truth(r);
      ++n_before;
    }
  if (n_before == 0) return f;
  e_before /= n_before;
  tr_before /= n_before;
  for (const auto& r : trace)
    if (r.t >= t_step + steady_from) tr_after = truth(r);
  const double change = tr_after - tr_before;
  for (const auto& r : trace) {
    if (r.t < t_step) continue;
    const double progress = (estimate(r) - e_before) / change;
    if (std::isnan(f.t90) && progress >= 0.9) f.t90 = r.t - t_step;
  }
  double s = 0.0, s2 = 0.0, err = 0.0;
  int n = 0;
  for (const auto& r : trace)
    if (r.t >= t_step + steady_from) {
      const double e = estimate(r);
      s += e;
      s2 += e * e;
      err += e - truth(r);
      ++n;
    }
  if (n > 1) {
    const double mean = s / n;
    f.sigma = std::sqrt(std::max(0.0, (s2 - n * mean * mean) / (n - 1)));
    f.final_error = err / n;
  }
  return f;
}

/// Figures of a disturbance step (paper Fig. 6): per axis, the t90 rise time of the force and
/// torque estimates after t_step (NaN for an axis whose truth changes by less than min_change)
/// and their steady-state spread over [t_step + steady_from, end].
struct DisturbanceStepFigures {
  Eigen::Vector3d force_t90 = Eigen::Vector3d::Constant(NAN), torque_t90 = Eigen::Vector3d::Constant(NAN);
  Eigen::Vector3d force_sigma = Eigen::Vector3d::Constant(NAN), torque_sigma = Eigen::Vector3d::Constant(NAN);
  Eigen::Vector3d force_error = Eigen::Vector3d::Constant(NAN), torque_error = Eigen::Vector3d::Constant(NAN);
  /// The slowest axis that steps (NaN if none does).
  double force_t90_max() const { return max_finite(force_t90); }
  double torque_t90_max() const { return max_finite(torque_t90); }
  static double max_finite(const Eigen::Vector3d& v) {
    double m = NAN;
    for (int i = 0; i < 3; ++i)
      if (std::isfinite(v(i))) m = std::isfinite(m) ? std::max(m, v(i)) : v(i);
    return m;
  }
};

template <int N>
DisturbanceStepFigures disturbance_step_figures(const std::vector<TraceRow<N>>& trace, double t_step,
                                                double steady_from, double min_force_change = 0.05,
                                                double min_torque_change = 0.005) {
  DisturbanceStepFigures f;
  for (int i = 0; i < 3; ++i) {
    const auto fe = [i](const TraceRow<N>& r) { return r.estimate.force_W(i); };
    const auto ft = [i](const TraceRow<N>& r) { return r.f_ext_true(i); };
    const auto te = [i](const TraceRow<N>& r) { return r.estimate.torque_B(i); };
    const auto tt = [i](const TraceRow<N>& r) { return r.eta_ext_true(i); };
    const EstimateStepFigures a = estimate_step_figures<N>(trace, t_step, steady_from, fe, ft);
    const EstimateStepFigures b = estimate_step_figures<N>(trace, t_step, steady_from, te, tt);
    double before_f = 0, after_f = 0, before_t = 0, after_t = 0;
    for (const auto& r : trace) {
      if (r.t < t_step) before_f = r.f_ext_true(i), before_t = r.eta_ext_true(i);
      after_f = r.f_ext_true(i), after_t = r.eta_ext_true(i);
    }
    if (std::abs(after_f - before_f) >= min_force_change) f.force_t90(i) = a.t90;
    if (std::abs(after_t - before_t) >= min_torque_change) f.torque_t90(i) = b.t90;
    f.force_sigma(i) = a.sigma, f.force_error(i) = a.final_error;
    f.torque_sigma(i) = b.sigma, f.torque_error(i) = b.final_error;
  }
  return f;
}

}  // namespace gust::sim
