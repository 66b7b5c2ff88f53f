// gust_fit_rotor_map: fits the voltage-dependent thrust and drag-torque maps of paper §II-B
// to a thrust-stand CSV (RCbenchmark / Tyto export or plain command,voltage,thrust[,torque]),
// prints the coefficients with their standard errors, the residual statistics, a residual
// profile over the command and a monotonicity check over the measured range, and writes the
// map in gust's rotor-map format (gust/model/rotor_map_io.hpp). Arguments through CLI11.
//
//   gust_fit_rotor_map tests/data/thrust-stand/rcbenchmark-steps-1s.csv --output map.csv
//
// Exit status: 0 fitted and valid on the command range (warnings allowed), 1 unreadable or
// malformed input (including a thrust that falls with the command), no fit, or a failed
// write, 2 bad usage, 3 the fitted map fails RotorMap::validate_on (nothing is written).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <exception>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/cli.hpp"

#include "gust/model/rotor_calibration.hpp"
#include "gust/model/rotor_map.hpp"
#include "gust/model/rotor_map_io.hpp"
#include "gust/model/thrust_stand_csv.hpp"

namespace {

// Below this the thrust fit explains too little of the measurement to be trusted.
constexpr double kMinThrustRSquared = 0.9;

struct Args {
  std::string input;
  std::string output;
  bool cpp = false;
  gust::ThrustStandCsvOptions csv;
  gust::CalibrationOptions fit;
};

using gust_examples::integer_in;
using gust_examples::number_in;
using gust_examples::pair_in;
using gust_examples::parse_finite;
using gust_examples::parse_pair;

// Returns 0 when the arguments are fine, 2 after printing a usage error, -1 after --help.
int parse_args(int argc, char** argv, Args& args) {
  CLI::App app{
      "Fits f(u,V) = sum_j (a_j + b_j V) u^j and eta(u,V) = sum_j (c_j + d_j V) u^j (u in [0,1])\n"
      "to a thrust-stand log (RCbenchmark/Tyto export, or plain command,voltage,thrust[,torque]).",
      "gust_fit_rotor_map"};
  bool plain = false, rcbenchmark = false, no_monotonic = false, no_torque = false;
  std::string steady, settle, pwm, range, command_unit = "auto", thrust_sign = "auto", voltage_terms = "auto";
  app.add_option("FILE.csv", args.input, "thrust-stand log")->required();
  auto* plain_opt = app.add_flag("--plain", plain, "read FILE as a plain CSV (SI units, command normalized or PWM us)");
  app.add_flag("--rcbenchmark", rcbenchmark, "require an RCbenchmark/Tyto header")->excludes(plain_opt);
  auto* steady_opt =
      app.add_option("--steady-state", steady,
                     "fit plateau averages of a step test, dropping S seconds (default 0.3) after each command change")
          ->expected(0, 1)
          ->type_name("[S]")
          ->check(number_in(0.0, 3600.0, "--steady-state=S needs a number of seconds in [0, 3600]"));
  app.add_option("--settle-samples", settle, "samples dropped after a change when there is no time column (5)")
      ->check(integer_in(1e6, "--settle-samples needs an integer in [0, 1000000]"));
  app.add_option("--pwm-range", pwm, "pulse widths of command 0 and 1 in us (default 1000:2000)")
      ->type_name("MIN:MAX")
      ->check(pair_in(1.0, 1e5, "--pwm-range needs MIN:MAX, e.g. 1000:2000"));
  app.add_option("--command-range", range,
                 "the commands the map is used on (the vehicle's command_min:command_max, normalized; default 0:1): "
                 "only samples in it are fitted, and the map is constrained and validated on it")
      ->type_name("LO:HI")
      ->check(pair_in(0.0, 1.0, "--command-range needs LO:HI in [0, 1], e.g. 0.4:1"));
  app.add_option("--command-unit", command_unit, "unit of a command column without one")
      ->check(CLI::IsMember({"auto", "normalized", "pwm", "percent"}));
  app.add_option("--thrust-sign", thrust_sign,
                 "auto|logged: keep the logged sign, negated: the load cell logs thrust negative; a thrust that "
                 "then falls with the command is refused")
      ->check(CLI::IsMember({"auto", "logged", "negated"}));
  app.add_option("--voltage-terms", voltage_terms, "fit the voltage terms b, d")
      ->check(CLI::IsMember({"auto", "fit", "none"}));
  app.add_flag("--no-monotonic", no_monotonic, "plain least squares, even if the map is then not invertible");
  app.add_flag("--no-torque", no_torque, "do not fit the drag torque (the map has no torque model)");
  app.add_option("--output", args.output, "write the fitted map (gust rotor-map format) to FILE")->type_name("FILE");
  app.add_flag("--cpp", args.cpp, "also print a C++ initializer of the map");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return -1;
  } catch (const CLI::ParseError& e) {
    std::cerr << "gust_fit_rotor_map: " << e.what() << "\n(gust_fit_rotor_map --help lists the options)\n";
    return 2;
  }
  if (plain) args.csv.format = gust::CsvFormat::kPlain;
  if (rcbenchmark) args.csv.format = gust::CsvFormat::kRcbenchmark;
  if (steady_opt->count() > 0) {
    args.fit.steady_state = true;
    if (!steady.empty()) parse_finite(steady, 0.0, 3600.0, args.fit.steady_state_options.settle_time_s);
  }
  double x = 0;
  if (!settle.empty() && parse_finite(settle, 0.0, 1e6, x))
    args.fit.steady_state_options.settle_samples = static_cast<std::size_t>(x);
  if (!pwm.empty()) parse_pair(pwm, 1.0, 1e5, args.csv.pwm.min_us, args.csv.pwm.max_us);
  if (!range.empty()) parse_pair(range, 0.0, 1.0, args.fit.command_min, args.fit.command_max);
  const std::map<std::string, gust::CommandUnit> units = {{"auto", gust::CommandUnit::kAuto},
                                                          {"normalized", gust::CommandUnit::kNormalized},
                                                          {"pwm", gust::CommandUnit::kPwmMicroseconds},
                                                          {"percent", gust::CommandUnit::kPercent}};
  args.csv.command_unit = units.at(command_unit);
  const std::map<std::string, gust::SignConvention> signs = {{"auto", gust::SignConvention::kAuto},
                                                             {"logged", gust::SignConvention::kAsLogged},
                                                             {"negated", gust::SignConvention::kNegated}};
  args.csv.thrust_sign = signs.at(thrust_sign);
  const std::map<std::string, gust::VoltageTerms> terms = {
      {"auto", gust::VoltageTerms::kAuto}, {"fit", gust::VoltageTerms::kFit}, {"none", gust::VoltageTerms::kNone}};
  args.fit.voltage_terms = terms.at(voltage_terms);
  args.fit.monotonic = !no_monotonic;
  args.fit.fit_torque = !no_torque;
  auto usage_error = [&](const gust::Validation& v) {
    std::cerr << "gust_fit_rotor_map: " << v.message() << "\n(gust_fit_rotor_map --help lists the options)\n";
    return 2;
  };
  const gust::Validation vc = args.csv.validate();
  if (!vc) return usage_error(vc);
  const gust::Validation vf = args.fit.validate();
  if (!vf) return usage_error(vf);
  return 0;
}

void print_coefficients(const char* name, const Eigen::Vector3d& x, const Eigen::Vector3d& y,
                        const Eigen::Matrix<double, 6, 6>& cov, const char* xs, const char* ys,
                        const char* unit) {
  std::cout << "  " << name << ":\n";
  for (int j = 0; j < 3; ++j) {
    std::cout << "    " << xs << j << " = " << std::setw(14) << x(j) << " +- " << std::setw(10)
              << std::sqrt(std::max(0.0, cov(2 * j, 2 * j))) << " " << unit << "    " << ys << j
              << " = " << std::setw(14) << y(j) << " +- " << std::setw(10)
              << std::sqrt(std::max(0.0, cov(2 * j + 1, 2 * j + 1))) << " " << unit << "/V\n";
  }
}

void print_stats(const char* name, const gust::FitStatistics& s, const char* unit) {
  std::cout << "  " << name << ": n = " << s.n << ", RMS = " << s.rms << " " << unit
            << ", max |r| = " << s.max_abs << " " << unit << ", R^2 = " << s.r_squared
            << ", sigma = " << s.sigma << " " << unit << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  const int rc = parse_args(argc, argv, args);
  if (rc == -1) return 0;
  if (rc != 0) return rc;

  gust::ThrustStandLog log;
  gust::RotorFit<double> fit;
  try {
    log = gust::read_thrust_stand_csv_file(args.input, args.csv);
    fit = gust::fit_rotor_map<double>(log.samples, args.fit);
  } catch (const std::exception& e) {
    std::cerr << "gust_fit_rotor_map: " << e.what() << "\n";
    return 1;
  }
  const gust::RotorMap<double>& map = fit.map;
  std::cout << std::setprecision(6);
  std::cout << "input: " << args.input << "\n" << log.summary();
  std::cout << "fit:\n";
  for (const std::string& n : fit.notes) std::cout << "  " << n << "\n";
  std::cout << "  measured command range [" << fit.command_min_used << ", "
            << fit.command_max_used << "] (PWM " << gust::pwm_from_command(fit.command_min_used, args.csv.pwm)
            << " - " << gust::pwm_from_command(fit.command_max_used, args.csv.pwm)
            << " us), voltage range [" << map.voltage_min << ", " << map.voltage_max << "] V\n";
  if (args.fit.steady_state) std::cout << "  " << fit.plateaus.size() << " plateaus\n";
  std::cout << "coefficients (+- 1 standard error of the unconstrained fit):\n";
  print_coefficients("thrust f(u,V) [N]", map.a, map.b, fit.thrust_covariance, "a", "b", "N");
  if (fit.torque_fitted)
    print_coefficients(fit.torque_rejected ? "torque eta(u,V) [N m], rejected" : "torque eta(u,V) [N m]",
                       fit.fitted_c, fit.fitted_d, fit.torque_covariance, "c", "d", "N m");
  std::cout << "residuals:\n";
  print_stats("thrust", fit.thrust, "N");
  if (fit.torque_fitted) print_stats("torque", fit.torque, "N m");
  std::cout << "thrust R^2 = " << fit.thrust.r_squared << "\n";
  if (!(fit.thrust.r_squared >= kMinThrustRSquared))
    std::cout << "warning: the thrust fit explains only R^2 = " << fit.thrust.r_squared << " < " << kMinThrustRSquared
              << " of the measured thrust: check the columns and units, drop transients (--steady-state) or "
                 "restrict --command-range to where the rotor behaves\n";
  if (fit.torque_fitted && fit.torque.r_squared < 0.5)
    std::cout << "warning: the torque fit explains little of the measured torque (R^2 = "
              << fit.torque.r_squared << "): the torque signal is near the load cell's noise\n";
  if (fit.torque_rejected) {
    // Where the torque was measured, to tell an extrapolation from a torque lost in noise.
    double t_lo = std::numeric_limits<double>::infinity(), t_hi = -t_lo;
    for (std::size_t k : fit.used_samples)
      if (k < log.samples.size() && std::isfinite(log.samples[k].torque_Nm)) {
        t_lo = std::min(t_lo, log.samples[k].command);
        t_hi = std::max(t_hi, log.samples[k].command);
      }
    gust::RotorMap<double> tq = map;
    tq.c = fit.fitted_c;
    tq.d = fit.fitted_d;
    tq.torque_known = true;
    const bool inside = std::isfinite(t_lo) && t_hi > t_lo && !tq.validate_torque_on(t_lo, t_hi).ok();
    std::cout << "warning: " << fit.torque_rejection.substr(fit.torque_rejection.find("torque"))
              << ": the fitted drag torque goes negative where the map is used, so the map is written without a "
                 "torque model (torque,unknown) and the thrust fit is kept. ";
    if (inside)
      std::cout << "It is negative inside the measured commands [" << t_lo << ", " << t_hi
                << "]: the torque signal is too weak for this fit; fit without torque (--no-torque) to silence this.\n";
    else
      std::cout << "The torque was measured on commands [" << t_lo << ", " << t_hi
                << "] only: to keep it, restrict --command-range to the commands the vehicle uses within them (e.g. "
                   "--command-range "
                << std::max(t_lo, args.fit.command_min) << ":" << std::min(t_hi, args.fit.command_max)
                << "), or fit without torque (--no-torque).\n";
  }

  // Residual profile: measured vs fitted thrust in 10 command bins of the fitted points.
  {
    std::vector<gust::RotorSample> pts;
    if (args.fit.steady_state) {
      for (const gust::Plateau& p : fit.plateaus) pts.push_back(p.mean);
    } else {
      for (std::size_t k : fit.used_samples) pts.push_back(log.samples[k]);
    }
    const int bins = 10;
    const double lo = fit.command_min_used, hi = fit.command_max_used;
    std::vector<double> n(bins, 0), meas(bins, 0), meas2(bins, 0), model(bins, 0);
    for (const gust::RotorSample& s : pts) {
      int b = hi > lo ? static_cast<int>((s.command - lo) / (hi - lo) * bins) : 0;
      const auto k = static_cast<std::size_t>(std::min(std::max(b, 0), bins - 1));
      n[k] += 1;
      meas[k] += s.thrust_N;
      meas2[k] += s.thrust_N * s.thrust_N;
      model[k] += map.thrust(s.command, s.voltage);
    }
    std::cout << "residual profile (thrust, mean per command bin):\n"
              << "      u range           n   measured [N]   fitted [N]   mean r [N]\n";
    // A bin mean below the previous one by more than 3 standard errors: the rotor (or ESC,
    // or battery) stops delivering more thrust for more command.
    double prev_mean = 0, prev_var = 0;
    bool have_prev = false;
    std::string fall;
    for (int b = 0; b < bins; ++b) {
      const auto k = static_cast<std::size_t>(b);
      if (n[k] == 0) continue;
      const double m = meas[k] / n[k], f = model[k] / n[k];
      const double var_mean = n[k] > 1 ? std::max(0.0, meas2[k] / n[k] - m * m) / (n[k] - 1) : 0.0;
      const double edge = lo + (hi - lo) * b / bins;
      std::cout << "  [" << std::setw(6) << edge << ", " << std::setw(6)
                << lo + (hi - lo) * (b + 1) / bins << ")  " << std::setw(5) << n[k] << "  "
                << std::setw(12) << m << "  " << std::setw(11) << f << "  " << std::setw(11)
                << m - f << "\n";
      if (have_prev && fall.empty() && m < prev_mean - 3.0 * std::sqrt(var_mean + prev_var)) {
        std::ostringstream os;
        os << "the measured thrust falls with the command above u = " << edge
           << " (ESC, motor or battery limit?); a monotonic map cannot follow it there. Consider "
              "--command-range 0:"
           << edge;
        fall = os.str();
      }
      prev_mean = m;
      prev_var = var_mean;
      have_prev = true;
    }
    if (!fall.empty()) std::cout << "warning: " << fall << "\n";
  }

  // Monotonicity over the measured range: a dense grid and every fitted sample.
  {
    double min_slope = std::numeric_limits<double>::infinity(), at_u = 0, at_v = 0;
    const int nu = 201, nv = 11;
    for (int i = 0; i < nu; ++i) {
      for (int j = 0; j < nv; ++j) {
        const double u = fit.command_min_used + (fit.command_max_used - fit.command_min_used) * i / (nu - 1);
        const double V = map.voltage_min + (map.voltage_max - map.voltage_min) * j / (nv - 1);
        const double s = map.dthrust_du(u, V);
        if (s < min_slope) {
          min_slope = s;
          at_u = u;
          at_v = V;
        }
      }
    }
    std::cout << "monotonicity over the measured range (u in [" << fit.command_min_used << ", "
              << fit.command_max_used << "], V in [" << map.voltage_min << ", " << map.voltage_max
              << "]): " << (min_slope > 0 ? "increasing" : "NOT increasing")
              << ", min dthrust/du = " << min_slope << " N at u = " << at_u << ", V = " << at_v
              << "\n";
  }

  const gust::Validation valid = map.validate_on(args.fit.command_min, args.fit.command_max);
  if (!valid) {
    std::cerr << "gust_fit_rotor_map: the fitted map is invalid: " << valid.message() << "\n";
    return 3;
  }
  std::cout << "map: valid on u in [" << args.fit.command_min << ", " << args.fit.command_max << "], V in ["
            << map.voltage_min << ", " << map.voltage_max << "] V\n";
  if (args.cpp) std::cout << gust::rotor_map_cpp_initializer(map);
  if (!args.output.empty()) {
    std::ofstream out(args.output);
    if (!out) {
      std::cerr << "gust_fit_rotor_map: cannot write '" << args.output << "'\n";
      return 1;
    }
    std::ostringstream src, range;
    src << "fitted by gust_fit_rotor_map from " << args.input << " (" << fit.thrust.n
        << " points, thrust RMS " << fit.thrust.rms << " N, R^2 " << fit.thrust.r_squared << ")";
    range << "valid on commands [" << args.fit.command_min << ", " << args.fit.command_max
          << "]: a vehicle's command_min and command_max must lie inside";
    gust::write_rotor_map(out, map, {src.str(), range.str()});
    // A full disk shows only when the buffer reaches the file: close before judging.
    out.close();
    if (out.fail()) {
      std::cerr << "gust_fit_rotor_map: error writing '" << args.output << "'\n";
      return 1;
    }
    std::cout << "wrote " << args.output << "\n";
  }
  std::cout.flush();
  if (!std::cout) {
    std::cerr << "gust_fit_rotor_map: error writing the report to standard output\n";
    return 1;
  }
  return 0;
}
