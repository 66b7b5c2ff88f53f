// Replays a flight log through the disturbance-estimator front end (DisturbanceEstimator with
// the EKF or UKF): the log's signals as time series in gust's frames (world ENU, body FLU, SI),
// whatever file they came from (PX4 ULog: gust/io/px4_ulog.hpp; CSV: the gust_replay tool),
// merged on the log's clock without look-ahead. The estimator steps at each position/velocity
// sample (the state estimator's output rate) with, of every other signal, the latest sample at
// or before that time; an attitude or rate sample older than max_measurement_age is left out
// of that step's measurement (its mask bits cleared), an input older than max_input_age is
// passed as not finite, so the front end holds its last one and reports kHealthInputRejected.
// The summary counts gated measurements, NIS statistics per group and the time spent in each
// health state. Offline code: allocates, never throws.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/estimation/disturbance_estimator.hpp"
#include "gust/estimation/estimator_health.hpp"

namespace gust::io {

/// A signal: times [s] and rows of `width` values.
struct ReplaySeries {
  std::string source;  ///< where it came from ("vehicle_local_position", a CSV column, …); empty: absent
  int width = 0;
  std::vector<double> t;
  std::vector<double> values;

  std::size_t size() const noexcept { return t.size(); }
  bool empty() const noexcept { return t.empty(); }
  const double* row(std::size_t i) const noexcept { return values.data() + i * static_cast<std::size_t>(width); }
  void push(double time, const double* v) {
    t.push_back(time);
    values.insert(values.end(), v, v + width);
  }
  /// Orders the samples by time (stable: equal times keep the file's order).
  void sort() {
    if (std::is_sorted(t.begin(), t.end())) return;
    std::vector<std::size_t> idx(t.size());
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return t[a] < t[b]; });
    ReplaySeries s;
    s.width = width;
    for (const std::size_t i : idx) s.push(t[i], row(i));
    t.swap(s.t);
    values.swap(s.values);
  }
};

/// Which front-end input the log provides (DisturbanceEstimator's step variants).
enum class ReplayInput : std::uint8_t {
  kEscNormalized,  ///< commands in [0, 1] + battery voltage: step()
  kEscPwm,         ///< pulse widths [µs] + battery voltage: step_pwm()
  kWrench,         ///< thrust [N] + body torque [N·m] (FLU): step_wrench()
  kNormalized,     ///< normalised thrust + hover thrust [+ torque]: step_normalized()
};

constexpr const char* to_string(ReplayInput i) noexcept {
  switch (i) {
    case ReplayInput::kEscNormalized: return "esc";
    case ReplayInput::kEscPwm: return "pwm";
    case ReplayInput::kWrench: return "wrench";
    case ReplayInput::kNormalized: return "normalized";
  }
  return "unknown";
}

/// A log in gust's frames. pos_vel: p_W, v_W (6; a NaN component is absent); attitude: q_W_B as
/// w, x, y, z (4); rates: ω_B (3); commands: one per rotor; voltage (1); wrench: T, η_B (4; η NaN
/// when unknown); thrust_normalized (1) and hover_thrust (1).
struct ReplayLog {
  ReplayInput input = ReplayInput::kEscNormalized;
  ReplaySeries pos_vel{"", 6, {}, {}}, attitude{"", 4, {}, {}}, rates{"", 3, {}, {}};
  ReplaySeries commands, voltage{"", 1, {}, {}}, wrench{"", 4, {}, {}};
  ReplaySeries thrust_normalized{"", 1, {}, {}}, hover_thrust{"", 1, {}, {}};
  std::vector<std::string> notes;  ///< what was read from where (for the summary)
  double duration() const { return pos_vel.empty() ? 0.0 : pos_vel.t.back() - pos_vel.t.front(); }
  void sort() {
    for (ReplaySeries* s : {&pos_vel, &attitude, &rates, &commands, &voltage, &wrench, &thrust_normalized, &hover_thrust})
      s->sort();
  }
};

struct ReplayOptions {
  double max_measurement_age = 0.05;  ///< [s] attitude and rates older than this are left out
  double max_input_age = 0.5;         ///< [s]
  double start = -std::numeric_limits<double>::infinity(), stop = std::numeric_limits<double>::infinity();
};

/// One estimator step, as gust_replay writes it.
struct ReplayRow {
  double t = 0.0;
  Status status = Status::kOk;
  EstimatorHealth health = EstimatorHealth::kUninitialized;
  std::uint32_t reasons = 0;
  WrenchEstimate<double> estimate;
  std::array<double, 4> nis{};  ///< per group (position, velocity, attitude, rates); NaN when not fused
  std::array<int, 4> dof{};
  std::array<bool, 4> gated{};
  Eigen::Matrix<double, 12, 1> z = Eigen::Matrix<double, 12, 1>::Zero();  ///< p, v, ZYX Euler, ω as fused
};

struct ReplaySummary {
  std::size_t steps = 0, skipped_no_input = 0, input_rejected = 0, failed_steps = 0;
  std::array<std::size_t, 4> fused{}, rejected{};
  std::array<double, 4> nis_sum{}, nis_sq_sum{};  ///< NIS per degree of freedom
  std::array<std::size_t, 4> nis_outside_95{};     ///< NIS beyond the 95 % χ² quantile of its dof
  std::array<double, 5> time_in_health{};          ///< [s], indexed by EstimatorHealth
  double nis_mean(int g) const { return fused[g] ? nis_sum[g] / static_cast<double>(fused[g]) : 0.0; }
};

namespace detail {
// 95 % quantiles of χ² with 1, 2, 3 degrees of freedom.
inline double chi2_95(int dof) { return dof <= 1 ? 3.841 : dof == 2 ? 5.991 : 7.815; }

// Index of the latest sample at or before t, advancing `i` (kept between calls: no look-ahead,
// each series is walked once); -1 when none yet.
inline long latest(const ReplaySeries& s, std::size_t& i, double t) {
  while (i < s.size() && s.t[i] <= t) ++i;
  return static_cast<long>(i) - 1;
}
}  // namespace detail

/// Replays `log` through `est` (a DisturbanceEstimator<Filter, N>); `sink(const ReplayRow&)` is
/// called after every step, `progress(double fraction)` every few thousand steps, and
/// `before(t, z)` just before each step (gust_tune reads the prior there).
template <class Estimator, class Sink, class Progress, class Before>
ReplaySummary replay(const ReplayLog& log, Estimator& est, const ReplayOptions& opt, Sink&& sink, Progress&& progress,
                     Before&& before) {
  using Scalar = typename Estimator::Scalar;
  constexpr int N = Estimator::Commands::RowsAtCompileTime;
  ReplaySummary sum;
  std::size_t ia = 0, ir = 0, ic = 0, iv = 0, iw = 0, it = 0, ih = 0;
  const auto fresh = [](const ReplaySeries& s, long k, double t, double age) {
    return k >= 0 && t - s.t[static_cast<std::size_t>(k)] <= age;
  };
  double t_prev = std::numeric_limits<double>::quiet_NaN();
  EstimatorHealth h_prev = EstimatorHealth::kUninitialized;
  ReplayRow row;
  const std::size_t n = log.pos_vel.size();
  for (std::size_t k = 0; k < n; ++k) {
    const double t = log.pos_vel.t[k];
    const long a = detail::latest(log.attitude, ia, t), r = detail::latest(log.rates, ir, t);
    const long c = detail::latest(log.commands, ic, t), v = detail::latest(log.voltage, iv, t);
    const long w = detail::latest(log.wrench, iw, t), u = detail::latest(log.thrust_normalized, it, t);
    const long hv = detail::latest(log.hover_thrust, ih, t);
    if (t < opt.start || t > opt.stop) continue;
    if ((k & 4095u) == 0u) progress(static_cast<double>(k) / static_cast<double>(n));

    VehicleMeasurement<Scalar> z;
    z.mask = 0;
    const double* pv = log.pos_vel.row(k);
    for (int i = 0; i < 6; ++i)
      if (std::isfinite(pv[i])) z.mask |= 1u << i;
    z.p_W = Eigen::Vector3d(pv[0], pv[1], pv[2]).cast<Scalar>();
    z.v_W = Eigen::Vector3d(pv[3], pv[4], pv[5]).cast<Scalar>();
    if (fresh(log.attitude, a, t, opt.max_measurement_age)) {
      const double* q = log.attitude.row(static_cast<std::size_t>(a));
      z.attitude_form = AttitudeForm::kQuaternion;
      z.q_W_B = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).cast<Scalar>();
      z.mask |= dist_meas::kAttitudeBits;
    }
    if (fresh(log.rates, r, t, opt.max_measurement_age)) {
      const double* o = log.rates.row(static_cast<std::size_t>(r));
      z.omega_B = Eigen::Vector3d(o[0], o[1], o[2]).cast<Scalar>();
      z.mask |= dist_meas::kRateBits;
    }

    before(t, z);
    Status s = Status::kOk;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    switch (log.input) {
      case ReplayInput::kEscNormalized:
      case ReplayInput::kEscPwm: {
        if (c < 0 || v < 0) {
          ++sum.skipped_no_input;
          continue;
        }
        typename Estimator::Commands cmd;
        const bool ok = fresh(log.commands, c, t, opt.max_input_age) && fresh(log.voltage, v, t, opt.max_input_age);
        for (int i = 0; i < N; ++i) cmd(i) = static_cast<Scalar>(ok ? log.commands.row(static_cast<std::size_t>(c))[i] : nan);
        const Scalar volt = static_cast<Scalar>(log.voltage.row(static_cast<std::size_t>(v))[0]);
        s = log.input == ReplayInput::kEscPwm ? est.step_pwm(t, cmd, volt, z) : est.step(t, cmd, volt, z);
        break;
      }
      case ReplayInput::kWrench: {
        if (w < 0) {
          ++sum.skipped_no_input;
          continue;
        }
        const double* x = log.wrench.row(static_cast<std::size_t>(w));
        WrenchInput<Scalar> in;
        in.thrust = static_cast<Scalar>(fresh(log.wrench, w, t, opt.max_input_age) ? x[0] : nan);
        in.torque_known = std::isfinite(x[1]);
        if (in.torque_known) in.torque_B = Eigen::Vector3d(x[1], x[2], x[3]).cast<Scalar>();
        s = est.step_wrench(t, in, z);
        break;
      }
      case ReplayInput::kNormalized: {
        if (u < 0 || hv < 0) {
          ++sum.skipped_no_input;
          continue;
        }
        const double thr = fresh(log.thrust_normalized, u, t, opt.max_input_age)
                               ? log.thrust_normalized.row(static_cast<std::size_t>(u))[0] : nan;
        s = est.step_normalized(t, static_cast<Scalar>(thr),
                                static_cast<Scalar>(log.hover_thrust.row(static_cast<std::size_t>(hv))[0]), z);
        break;
      }
    }
    ++sum.steps;
    if (std::isfinite(t_prev)) sum.time_in_health[static_cast<std::size_t>(h_prev)] += t - t_prev;
    t_prev = t;
    h_prev = est.health();
    if ((est.health_reasons() & kHealthInputRejected) != 0u) ++sum.input_rejected;
    if (!is_ok(s) && s != Status::kGated && s != Status::kFallback && s != Status::kSaturated) ++sum.failed_steps;

    row.t = t;
    row.status = s;
    row.health = est.health();
    row.reasons = est.health_reasons();
    const auto e = est.estimate();
    row.estimate.force_W = e.force_W.template cast<double>();
    row.estimate.torque_B = e.torque_B.template cast<double>();
    row.estimate.force_cov = e.force_cov.template cast<double>();
    row.estimate.torque_cov = e.torque_cov.template cast<double>();
    row.estimate.valid = e.valid;
    row.z.segment<3>(0) = z.p_W.template cast<double>();
    row.z.segment<3>(3) = z.v_W.template cast<double>();
    row.z.segment<3>(6) = z.euler().template cast<double>();
    row.z.segment<3>(9) = z.omega_B.template cast<double>();
    for (int g = 0; g < 4; ++g) {
      const auto& info = est.filter().group_info(g);
      row.dof[g] = info.dof;
      row.gated[g] = info.gated;
      row.nis[g] = info.dof > 0 ? static_cast<double>(info.nis) : nan;
      if (info.dof > 0) {
        const double per = static_cast<double>(info.nis) / info.dof;
        ++sum.fused[g];
        sum.nis_sum[g] += per;
        sum.nis_sq_sum[g] += per * per;
        if (static_cast<double>(info.nis) > detail::chi2_95(info.dof)) ++sum.nis_outside_95[g];
        if (info.gated) ++sum.rejected[g];
      }
    }
    sink(row);
  }
  progress(1.0);
  return sum;
}

template <class Estimator, class Sink, class Progress>
ReplaySummary replay(const ReplayLog& log, Estimator& est, const ReplayOptions& opt, Sink&& sink, Progress&& progress) {
  return replay(log, est, opt, sink, progress, [](double, const VehicleMeasurement<typename Estimator::Scalar>&) {});
}

}  // namespace gust::io
