// Needs C++ exceptions (offline code: rotor-map calibration); #errors without them.
// Least-squares calibration of the voltage-dependent rotor maps of paper §II-B
// (gust/model/rotor_map.hpp) from thrust-stand samples (u, V, f[, η]): which samples enter,
// whether voltage terms are identifiable, the monotone thrust fit and the torque fit, with
// residual statistics and parameter covariances. The regression is detail/calibration_lsq.hpp,
// the monotonicity constraints detail/monotone_lsq.hpp, step logs steady_state.hpp.
// Runs once, offline: dynamic Eigen types and exceptions are fine here.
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
#include "gust/model/detail/calibration_lsq.hpp"
#include "gust/model/detail/monotone_lsq.hpp"
#include "gust/model/rotor_map.hpp"
#include "gust/model/rotor_sample.hpp"
#include "gust/model/steady_state.hpp"

namespace gust {

enum class VoltageTerms : std::uint8_t {
  kAuto,  ///< Fit b_j, d_j when the voltage varies enough; otherwise fit a_j, c_j only.
  kFit,   ///< Always fit the voltage terms (fails if they are not identifiable).
  kNone,  ///< Never: b = d = 0 (a map measured at one voltage).
};

struct CalibrationOptions {
  bool steady_state = false;            ///< Fit plateau averages instead of every sample.
  SteadyStateOptions steady_state_options;
  /// The commands the map will be used on (a vehicle's [command_min, command_max]): samples
  /// outside are not used, and the thrust is constrained monotone and the torque checked
  /// non-negative on this range only (RotorMap::validate_on).
  double command_min = 0.0;
  double command_max = 1.0;
  bool fit_torque = true;               ///< Fit η when enough samples carry a torque; else no torque model.
  VoltageTerms voltage_terms = VoltageTerms::kAuto;
  double min_relative_voltage_spread = 0.005;  ///< kAuto: (V_max − V_min) / V_mean needed.
  bool monotonic = true;                ///< Constrain the thrust fit to pass validate_on(command range).
  double min_slope_fraction = 0.01;     ///< Minimum df/du at the corners, as a fraction of the
                                        ///< measured thrust span (per unit command).

  Validation validate() const {
    Validation v("calibration");
    v.merge(steady_state_options.validate());
    v.in_range("command_min", command_min, 0.0, 1.0)
        .in_range("command_max", command_max, 0.0, 1.0)
        .less("command_min", command_min, "command_max", command_max)
        .non_negative("min_relative_voltage_spread", min_relative_voltage_spread)
        .positive("min_slope_fraction", min_slope_fraction)
        .in_range("min_slope_fraction", min_slope_fraction, 0.0, 1.0);
    return v;
  }
};

template <typename Scalar = double>
struct RotorFit {
  RotorMap<Scalar> map;
  FitStatistics thrust;
  FitStatistics torque;              ///< n = 0 when the torque was not fitted.
  bool torque_fitted = false;        ///< A torque regression ran (fit_torque and enough samples).
  /// The fitted torque is negative somewhere on the command range × the measured voltages (a
  /// bad extrapolation, or a torque near the load cell's noise): the map has no torque model
  /// (map.torque_known false), the rejected coefficients are in fitted_c / fitted_d and
  /// torque_rejection says where it went negative. Fit a narrower command range or no torque.
  bool torque_rejected = false;
  std::string torque_rejection;
  Eigen::Vector3d fitted_c = Eigen::Vector3d::Zero();
  Eigen::Vector3d fitted_d = Eigen::Vector3d::Zero();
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

/// Fits thrust (and torque) maps to `samples`. Throws std::invalid_argument for bad options
/// and std::runtime_error when the data cannot determine the map (too few samples, a single
/// command, no plateau in a steady-state fit, ...). The map's voltage range is the measured
/// one; check `fit.map.validate_on(options.command_min, options.command_max)` before using the
/// result (with monotonic = false the thrust is not constrained). Without torque data, or with
/// a torque that goes negative on the range (torque_rejected), the map has no torque model.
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

  // Monotonicity constraints at the corners of [command_min, command_max] × [V_min, V_max].
  fit.min_slope = options.min_slope_fraction * std::max(f_max - f_min, 1e-12);
  Eigen::MatrixXd G(0, with_v ? 6 : 3);
  Eigen::VectorXd h(0);
  if (options.monotonic)
    detail::corner_slope_constraints(with_v, fit.min_slope, options.command_min, options.command_max, G, h);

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
    os << "monotonicity constraint active at " << th.active << " corner(s) of [" << options.command_min << ", "
       << options.command_max << "] x [V_min, V_max]: the unconstrained fit was not increasing";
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
    fit.fitted_c = map.c;
    fit.fitted_d = map.d;
    const Validation tv = map.validate_torque_on(options.command_min, options.command_max);
    if (!tv.ok()) {
      fit.torque_rejected = true;
      fit.torque_rejection = std::string(tv.message());
      map = map.without_torque();
      fit.notes.push_back("torque model disabled: " + fit.torque_rejection);
    }
  } else {
    map = map.without_torque();
    fit.notes.push_back(options.fit_torque ? "torque not fitted: fewer than " + std::to_string(need) +
                                                 " samples with a torque; no torque model"
                                           : std::string("torque not fitted (option): no torque model"));
  }
  fit.map = map.template cast<Scalar>();
  return fit;
}

}  // namespace gust
