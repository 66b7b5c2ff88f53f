// Needs C++ exceptions (offline code: rotor-map calibration); #errors without them.
// Least-squares calibration of the voltage-dependent rotor maps of paper §II-B
// (gust/model/rotor_map.hpp) from thrust-stand samples (u, V, f[, η]), with residual
// statistics, parameter covariances and an optional steady-state extraction for step logs.
// Runs once, offline: dynamic Eigen types and exceptions are fine here.
//
// Model (per map): y = θᵀ φ(u, V), θ = [a0 b0 a1 b1 a2 b2] (thrust) or [c0 d0 c1 d1 c2 d2]
// (torque), φ = [1, V, u, uV, u², u²V]. The regression is solved by column-pivoting QR on
// centred and scaled voltage columns (raw [1, V] columns are nearly collinear at V ≈ 12 V);
// the covariance is σ̂² (XᵀX)⁻¹ with σ̂² = SSR / (n − p), obtained from the R factor.
//
// Monotonicity: rotor_map validate() requires df/du > 0 on [0, 1] × [V_min, V_max]. df/du is
// linear in θ and bilinear in (u, V), so the requirement is exactly four linear inequalities
// (the corners). With `monotonic` (default) the thrust fit is the least-squares fit subject
// to df/du >= min_slope at the corners: a convex QP with at most 4 constraints, solved
// exactly by enumerating the 16 active sets (each an equality-constrained least squares).
// When the unconstrained fit already satisfies them, both are identical.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "gust/core/exceptions.hpp"
#include "gust/core/validate.hpp"
#include "gust/model/rotor_map.hpp"
#include "gust/model/rotor_sample.hpp"

namespace gust {

/// How to find the steady state of a step test (RCbenchmark "steps" scripts hold each
/// command for ~1 s): split the log where the command changes, drop the transient at the
/// start of each constant-command segment, average the rest (the plateau).
struct SteadyStateOptions {
  double settle_time_s = 0.3;        ///< Dropped after each command change (logs with time).
  std::size_t settle_samples = 5;    ///< Dropped after each change when a sample has no time.
  std::size_t min_samples = 3;       ///< Plateaus with fewer settled samples are discarded.
  double command_tolerance = 1e-4;   ///< Commands closer than this are one step (0.1 µs of PWM).

  Validation validate() const {
    Validation v("steady_state");
    v.non_negative("settle_time_s", settle_time_s)
        .require(min_samples >= 1, "min_samples", "must be >= 1")
        .positive("command_tolerance", command_tolerance);
    return v;
  }
};

/// One constant-command segment of a step log and the average of its settled part.
struct Plateau {
  std::size_t segment_begin = 0;  ///< First sample of the constant-command segment.
  std::size_t segment_end = 0;    ///< One past its last sample.
  std::size_t begin = 0;          ///< First settled sample averaged.
  std::size_t end = 0;            ///< One past the last settled sample averaged.
  RotorSample mean;               ///< Average of samples [begin, end) (torque: of the finite ones).
  double thrust_std = 0.0;        ///< Sample standard deviation of the thrust on the plateau [N].
};

/// Splits `samples` (in log order) into constant-command segments, drops each segment's
/// transient and averages the rest. Segments too short to settle are skipped, so a ramp log
/// (command changing every sample) yields no plateau at all.
inline std::vector<Plateau> extract_steady_state(const std::vector<RotorSample>& samples,
                                                 const SteadyStateOptions& options = {}) {
  validated(options);
  std::vector<Plateau> plateaus;
  std::size_t seg = 0;
  while (seg < samples.size()) {
    std::size_t seg_end = seg + 1;
    while (seg_end < samples.size() &&
           std::abs(samples[seg_end].command - samples[seg].command) <= options.command_tolerance)
      ++seg_end;
    std::size_t begin = seg;
    const double t0 = samples[seg].time_s;
    if (std::isfinite(t0)) {
      while (begin < seg_end && !(samples[begin].time_s - t0 >= options.settle_time_s)) ++begin;
    } else {
      begin = std::min(seg_end, seg + options.settle_samples);
    }
    if (seg_end - begin >= options.min_samples && std::isfinite(samples[seg].command)) {
      Plateau p;
      p.segment_begin = seg;
      p.segment_end = seg_end;
      p.begin = begin;
      p.end = seg_end;
      const double n = static_cast<double>(seg_end - begin);
      double u = 0, v = 0, f = 0, t = 0, eta = 0;
      std::size_t n_eta = 0;
      for (std::size_t k = begin; k < seg_end; ++k) {
        u += samples[k].command;
        v += samples[k].voltage;
        f += samples[k].thrust_N;
        t += samples[k].time_s;
        if (std::isfinite(samples[k].torque_Nm)) {
          eta += samples[k].torque_Nm;
          ++n_eta;
        }
      }
      p.mean.command = u / n;
      p.mean.voltage = v / n;
      p.mean.thrust_N = f / n;
      p.mean.time_s = t / n;
      p.mean.torque_Nm =
          n_eta > 0 ? eta / static_cast<double>(n_eta) : std::numeric_limits<double>::quiet_NaN();
      double ss = 0;
      for (std::size_t k = begin; k < seg_end; ++k)
        ss += (samples[k].thrust_N - p.mean.thrust_N) * (samples[k].thrust_N - p.mean.thrust_N);
      p.thrust_std = n > 1 ? std::sqrt(ss / (n - 1)) : 0.0;
      if (std::isfinite(p.mean.voltage) && std::isfinite(p.mean.thrust_N)) plateaus.push_back(p);
    }
    seg = seg_end;
  }
  return plateaus;
}

enum class VoltageTerms : std::uint8_t {
  kAuto,  ///< Fit b_j, d_j when the voltage varies enough; otherwise fit a_j, c_j only.
  kFit,   ///< Always fit the voltage terms (fails if they are not identifiable).
  kNone,  ///< Never: b = d = 0 (a map measured at one voltage).
};

struct CalibrationOptions {
  bool steady_state = false;            ///< Fit plateau averages instead of every sample.
  SteadyStateOptions steady_state_options;
  double command_min = 0.0;             ///< Samples with a command outside [min, max] are not used.
  double command_max = 1.0;
  bool fit_torque = true;               ///< Fit η when enough samples carry a torque.
  VoltageTerms voltage_terms = VoltageTerms::kAuto;
  double min_relative_voltage_spread = 0.005;  ///< kAuto: (V_max − V_min) / V_mean needed.
  bool monotonic = true;                ///< Constrain the thrust fit to pass validate().
  double min_slope_fraction = 0.01;     ///< Minimum df/du at the corners, as a fraction of the
                                        ///< measured thrust span (per unit command).

  Validation validate() const {
    Validation v("calibration");
    v.merge(steady_state_options.validate());
    v.in_range("command_min", command_min, 0.0, 1.0)
        .in_range("command_max", command_max, 0.0, 1.0)
        .less("command_min", command_min, "command_max", command_max)
        .non_negative("min_relative_voltage_spread", min_relative_voltage_spread)
        .positive("min_slope_fraction", min_slope_fraction);
    return v;
  }
};

struct FitStatistics {
  std::size_t n = 0;        ///< Samples (or plateaus) used.
  double rms = 0.0;         ///< sqrt(mean r²).
  double max_abs = 0.0;     ///< max |r|.
  double r_squared = 0.0;   ///< 1 − SSR / SST.
  double sigma = 0.0;       ///< Residual standard error sqrt(SSR / (n − p)).
};

template <typename Scalar = double>
struct RotorFit {
  RotorMap<Scalar> map;
  FitStatistics thrust;
  FitStatistics torque;              ///< n = 0 when the torque was not fitted.
  bool torque_fitted = false;
  bool voltage_terms_fitted = false;
  /// Covariance of [a0 b0 a1 b1 a2 b2] (and of [c0 d0 ...]) of the unconstrained fit;
  /// rows/columns of unfitted voltage terms are zero.
  Eigen::Matrix<double, 6, 6> thrust_covariance = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 6> torque_covariance = Eigen::Matrix<double, 6, 6>::Zero();
  int active_monotonic_constraints = 0;  ///< Corners where df/du = min_slope in the result.
  double min_slope = 0.0;                ///< The min_slope the constraints used [N].
  std::vector<std::size_t> used_samples; ///< Indices of the input samples that entered the fit.
  std::vector<Plateau> plateaus;         ///< The plateaus fitted (steady_state only).
  double command_min_used = 0.0;         ///< Measured command range of the fit.
  double command_max_used = 0.0;
  std::vector<std::string> notes;        ///< What the fit decided, for reports.
};

namespace detail {

struct LsqPoint {
  double u, v, y;
};

struct LsqResult {
  Eigen::Matrix<double, 6, 1> theta = Eigen::Matrix<double, 6, 1>::Zero();  // [x0 y0 x1 y1 x2 y2]
  Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();
  FitStatistics stats;
  int active = 0;
};

// Regressors in the centred voltage vc = (V − V_c) / V_s; `with_v` selects the 6- or 3-term model.
inline Eigen::RowVectorXd lsq_row(double u, double vc, bool with_v) {
  Eigen::RowVectorXd r(with_v ? 6 : 3);
  if (with_v)
    r << 1.0, vc, u, u * vc, u * u, u * u * vc;
  else
    r << 1.0, u, u * u;
  return r;
}

// Least squares of y on φ(u, vc), optionally subject to G θ' >= h (θ' in centred units),
// solved by active-set enumeration of the KKT systems (at most 4 constraints).
inline LsqResult solve_lsq(const std::vector<LsqPoint>& pts, double v_center, double v_scale,
                           bool with_v, const Eigen::MatrixXd& G, const Eigen::VectorXd& h) {
  const Eigen::Index p = with_v ? 6 : 3;
  const Eigen::Index n = static_cast<Eigen::Index>(pts.size());
  Eigen::MatrixXd X(n, p);
  Eigen::VectorXd y(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    X.row(k) = lsq_row(pts[k].u, (pts[k].v - v_center) / v_scale, with_v);
    y(k) = pts[k].y;
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(X);
  if (qr.rank() < p)
    throw std::runtime_error(
        "rotor calibration: the regression is rank deficient (need at least 3 distinct "
        "commands, and voltages that vary independently of the command to fit voltage terms)");
  Eigen::VectorXd theta = qr.solve(y);

  // (XᵀX)⁻¹ = P R⁻¹ R⁻ᵀ Pᵀ from X P = Q R.
  const Eigen::MatrixXd R = qr.matrixR().topLeftCorner(p, p).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd Rinv =
      R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(p, p));
  const Eigen::MatrixXd P = qr.colsPermutation();
  const Eigen::MatrixXd XtX_inv = P * Rinv * Rinv.transpose() * P.transpose();

  int active = 0;
  if (G.rows() > 0) {
    const double tol = 1e-12 * std::max(1.0, h.cwiseAbs().maxCoeff());
    const bool feasible = ((G * theta - h).array() >= -tol).all();
    if (!feasible) {
      const Eigen::MatrixXd H = X.transpose() * X;
      const Eigen::VectorXd g = X.transpose() * y;
      const int m = static_cast<int>(G.rows());
      double best = std::numeric_limits<double>::infinity();
      Eigen::VectorXd best_theta = theta;
      for (unsigned set = 1; set < (1u << m); ++set) {
        std::vector<int> rows;
        for (int i = 0; i < m; ++i)
          if (set & (1u << i)) rows.push_back(i);
        const Eigen::Index s = static_cast<Eigen::Index>(rows.size());
        Eigen::MatrixXd K = Eigen::MatrixXd::Zero(p + s, p + s);
        Eigen::VectorXd rhs(p + s);
        K.topLeftCorner(p, p) = H;
        rhs.head(p) = g;
        for (Eigen::Index i = 0; i < s; ++i) {
          K.block(p + i, 0, 1, p) = G.row(rows[static_cast<std::size_t>(i)]);
          K.block(0, p + i, p, 1) = G.row(rows[static_cast<std::size_t>(i)]).transpose();
          rhs(p + i) = h(rows[static_cast<std::size_t>(i)]);
        }
        const Eigen::FullPivLU<Eigen::MatrixXd> lu(K);
        if (!lu.isInvertible()) continue;
        const Eigen::VectorXd sol = lu.solve(rhs);
        const Eigen::VectorXd cand = sol.head(p);
        if (!((G * cand - h).array() >= -tol).all()) continue;
        const double obj = (X * cand - y).squaredNorm();
        if (obj < best) {
          best = obj;
          best_theta = cand;
        }
      }
      if (!std::isfinite(best))
        throw std::runtime_error("rotor calibration: no monotonic fit satisfies the constraints");
      theta = best_theta;
    }
    active = static_cast<int>(((G * theta - h).array() <= tol).count());
  }

  LsqResult out;
  const Eigen::VectorXd r = y - X * theta;
  const double ssr = r.squaredNorm();
  const double sst = (y.array() - y.mean()).square().sum();
  out.stats.n = static_cast<std::size_t>(n);
  out.stats.rms = std::sqrt(ssr / static_cast<double>(n));
  out.stats.max_abs = r.cwiseAbs().maxCoeff();
  out.stats.r_squared = sst > 0 ? 1.0 - ssr / sst : (ssr > 0 ? 0.0 : 1.0);
  out.stats.sigma = std::sqrt(ssr / static_cast<double>(n - p));
  out.active = active;

  // Back to the original coefficients: x_j + y_j V = (x'_j − y'_j V_c / V_s) + (y'_j / V_s) V.
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(6, p);
  if (with_v) {
    for (int j = 0; j < 3; ++j) {
      T(2 * j, 2 * j) = 1.0;
      T(2 * j, 2 * j + 1) = -v_center / v_scale;
      T(2 * j + 1, 2 * j + 1) = 1.0 / v_scale;
    }
  } else {
    for (int j = 0; j < 3; ++j) T(2 * j, j) = 1.0;
  }
  out.theta = T * theta;
  const double sigma2 = out.stats.sigma * out.stats.sigma;
  out.cov = sigma2 * T * XtX_inv * T.transpose();
  return out;
}

}  // namespace detail

/// Fits thrust (and torque) maps to `samples`. Throws std::invalid_argument for bad options
/// and std::runtime_error when the data cannot determine the map (too few samples, a single
/// command, no plateau in a steady-state fit, ...). The map's voltage range is the measured
/// one; check `fit.map.validate()` before using the result (the torque is not constrained).
template <typename Scalar = double>
RotorFit<Scalar> fit_rotor_map(const std::vector<RotorSample>& samples,
                               const CalibrationOptions& options = {}) {
  validated(options);
  RotorFit<Scalar> fit;

  // Candidate points: every sample, or the plateau averages.
  std::vector<RotorSample> points;
  std::vector<std::size_t> origin;  // plateau index or sample index per point
  if (options.steady_state) {
    fit.plateaus = extract_steady_state(samples, options.steady_state_options);
    if (fit.plateaus.empty()) {
      std::ostringstream os;
      os << "rotor calibration: steady-state extraction found no plateau of >= "
         << options.steady_state_options.min_samples << " settled samples in " << samples.size()
         << " samples (is the log a ramp rather than a step test?)";
      throw std::runtime_error(os.str());
    }
    for (std::size_t i = 0; i < fit.plateaus.size(); ++i) {
      points.push_back(fit.plateaus[i].mean);
      origin.push_back(i);
    }
  } else {
    points = samples;
    for (std::size_t i = 0; i < samples.size(); ++i) origin.push_back(i);
  }

  std::vector<RotorSample> used;
  std::vector<Plateau> used_plateaus;
  std::size_t rejected_range = 0, rejected_nonfinite = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const RotorSample& s = points[i];
    if (!std::isfinite(s.command) || !std::isfinite(s.voltage) || !std::isfinite(s.thrust_N)) {
      ++rejected_nonfinite;
      continue;
    }
    if (s.command < options.command_min || s.command > options.command_max) {
      ++rejected_range;
      continue;
    }
    used.push_back(s);
    if (options.steady_state) {
      const Plateau& pl = fit.plateaus[origin[i]];
      used_plateaus.push_back(pl);
      for (std::size_t k = pl.begin; k < pl.end; ++k) fit.used_samples.push_back(k);
    } else {
      fit.used_samples.push_back(origin[i]);
    }
  }
  if (options.steady_state) fit.plateaus = used_plateaus;
  {
    std::ostringstream os;
    os << "used " << used.size() << (options.steady_state ? " plateaus" : " samples");
    if (rejected_range > 0)
      os << ", " << rejected_range << " outside the command range [" << options.command_min
         << ", " << options.command_max << "]";
    if (rejected_nonfinite > 0) os << ", " << rejected_nonfinite << " with missing values";
    fit.notes.push_back(os.str());
  }
  if (used.size() < 4)
    throw std::runtime_error("rotor calibration: need at least 4 usable samples (got " +
                             std::to_string(used.size()) + ")");

  double v_min = used[0].voltage, v_max = used[0].voltage, v_sum = 0.0;
  double u_min = used[0].command, u_max = used[0].command;
  double f_min = used[0].thrust_N, f_max = used[0].thrust_N;
  for (const RotorSample& s : used) {
    v_min = std::min(v_min, s.voltage);
    v_max = std::max(v_max, s.voltage);
    v_sum += s.voltage;
    u_min = std::min(u_min, s.command);
    u_max = std::max(u_max, s.command);
    f_min = std::min(f_min, s.thrust_N);
    f_max = std::max(f_max, s.thrust_N);
  }
  fit.command_min_used = u_min;
  fit.command_max_used = u_max;
  const double v_mean = v_sum / static_cast<double>(used.size());
  const double spread = v_mean > 0 ? (v_max - v_min) / v_mean : 0.0;
  bool with_v = false;
  switch (options.voltage_terms) {
    case VoltageTerms::kFit: with_v = true; break;
    case VoltageTerms::kNone: with_v = false; break;
    case VoltageTerms::kAuto: with_v = spread >= options.min_relative_voltage_spread; break;
  }
  if (with_v && used.size() < 7)
    throw std::runtime_error("rotor calibration: need at least 7 usable samples to fit voltage terms");
  if (!with_v) {
    std::ostringstream os;
    os << "voltage terms not fitted (relative voltage spread " << spread << "): b = d = 0";
    fit.notes.push_back(os.str());
  }
  const double v_scale = with_v ? std::max(0.5 * (v_max - v_min), 1e-9) : 1.0;
  const double v_center = with_v ? 0.5 * (v_max + v_min) : 0.0;

  // Monotonicity constraints at the corners of [0, 1] × [V_min, V_max].
  fit.min_slope = options.min_slope_fraction * std::max(f_max - f_min, 1e-12);
  Eigen::MatrixXd G(0, with_v ? 6 : 3);
  Eigen::VectorXd h(0);
  if (options.monotonic) {
    const int m = with_v ? 4 : 2;
    G.resize(m, with_v ? 6 : 3);
    h.setConstant(m, fit.min_slope);
    int row = 0;
    for (const double u : {0.0, 1.0}) {
      if (with_v) {
        for (const double vc : {-1.0, 1.0}) {  // V_min, V_max in centred units
          G.row(row++) << 0.0, 0.0, 1.0, vc, 2.0 * u, 2.0 * u * vc;
        }
      } else {
        G.row(row++) << 0.0, 1.0, 2.0 * u;
      }
    }
  }

  std::vector<detail::LsqPoint> pts;
  pts.reserve(used.size());
  for (const RotorSample& s : used) pts.push_back({s.command, s.voltage, s.thrust_N});
  const detail::LsqResult th = detail::solve_lsq(pts, v_center, v_scale, with_v, G, h);
  fit.thrust = th.stats;
  fit.thrust_covariance = th.cov;
  fit.active_monotonic_constraints = th.active;
  fit.voltage_terms_fitted = with_v;
  if (th.active > 0) {
    std::ostringstream os;
    os << "monotonicity constraint active at " << th.active
       << " corner(s) of [0, 1] x [V_min, V_max]: the unconstrained fit was not increasing";
    fit.notes.push_back(os.str());
  }

  RotorMap<double> map;
  for (int j = 0; j < 3; ++j) {
    map.a(j) = th.theta(2 * j);
    map.b(j) = th.theta(2 * j + 1);
  }
  map.voltage_min = v_min;
  map.voltage_max = v_max;

  std::vector<detail::LsqPoint> tq;
  if (options.fit_torque) {
    for (const RotorSample& s : used)
      if (std::isfinite(s.torque_Nm)) tq.push_back({s.command, s.voltage, s.torque_Nm});
  }
  const std::size_t need = with_v ? 7 : 4;
  if (tq.size() >= need) {
    const detail::LsqResult tr = detail::solve_lsq(tq, v_center, v_scale, with_v,
                                                   Eigen::MatrixXd(0, with_v ? 6 : 3),
                                                   Eigen::VectorXd(0));
    for (int j = 0; j < 3; ++j) {
      map.c(j) = tr.theta(2 * j);
      map.d(j) = tr.theta(2 * j + 1);
    }
    fit.torque = tr.stats;
    fit.torque_covariance = tr.cov;
    fit.torque_fitted = true;
  } else if (options.fit_torque) {
    fit.notes.push_back("torque not fitted: fewer than " + std::to_string(need) +
                        " samples with a torque; c = d = 0");
  }
  fit.map = map.template cast<Scalar>();
  return fit;
}

}  // namespace gust
