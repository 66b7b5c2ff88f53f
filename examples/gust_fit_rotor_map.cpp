// gust_fit_rotor_map: fits the voltage-dependent thrust and drag-torque maps of paper §II-B
// to a thrust-stand CSV (RCbenchmark / Tyto export or plain command,voltage,thrust[,torque]),
// prints the coefficients with their standard errors, the residual statistics, a residual
// profile over the command and a monotonicity check over the measured range, and writes the
// map in gust's rotor-map format (gust/model/rotor_map_io.hpp).
//
//   gust_fit_rotor_map tests/data/thrust-stand/rcbenchmark-steps-1s.csv --output map.csv
//
// Exit status: 0 fitted and valid, 1 unreadable/malformed input or no fit, 2 bad usage,
// 3 the fitted map fails RotorMap::validate() (nothing is written).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "gust/model/rotor_calibration.hpp"
#include "gust/model/rotor_map.hpp"
#include "gust/model/rotor_map_io.hpp"
#include "gust/model/thrust_stand_csv.hpp"

namespace {

const char* kUsage =
    "usage: gust_fit_rotor_map [options] FILE.csv\n"
    "\n"
    "Fits f(u,V) = sum_j (a_j + b_j V) u^j and eta(u,V) = sum_j (c_j + d_j V) u^j (u in [0,1])\n"
    "to a thrust-stand log (RCbenchmark/Tyto export, or plain command,voltage,thrust[,torque]).\n"
    "\n"
    "options:\n"
    "  --plain                 read FILE as a plain CSV (SI units, command normalized or PWM us)\n"
    "  --rcbenchmark           require an RCbenchmark/Tyto header\n"
    "  --steady-state[=S]      fit plateau averages of a step test, dropping S seconds\n"
    "                          (default 0.3) after each command change\n"
    "  --settle-samples N      samples dropped after a change when there is no time column (5)\n"
    "  --pwm-range MIN:MAX     pulse widths of command 0 and 1 in us (default 1000:2000)\n"
    "  --command-range LO:HI   fit only samples with LO <= u <= HI (normalized; default 0:1)\n"
    "  --command-unit U        unit of a command column without one: auto|normalized|pwm|percent\n"
    "  --thrust-sign S         auto|logged|negated (default auto: detected from the data)\n"
    "  --voltage-terms T       auto|fit|none (default auto)\n"
    "  --no-monotonic          plain least squares, even if the map is then not invertible\n"
    "  --no-torque             do not fit the drag torque\n"
    "  --output FILE           write the fitted map (gust rotor-map format) to FILE\n"
    "  --cpp                   also print a C++ initializer of the map\n"
    "  -h, --help              this text\n";

struct Args {
  std::string input;
  std::string output;
  bool cpp = false;
  gust::ThrustStandCsvOptions csv;
  gust::CalibrationOptions fit;
};

bool parse_pair(const std::string& s, double& a, double& b) {
  const std::size_t sep = s.find_first_of(":,");
  if (sep == std::string::npos) return false;
  char* end = nullptr;
  const std::string first = s.substr(0, sep), second = s.substr(sep + 1);
  a = std::strtod(first.c_str(), &end);
  if (first.empty() || *end != '\0') return false;
  b = std::strtod(second.c_str(), &end);
  return !second.empty() && *end == '\0';
}

bool parse_double(const std::string& s, double& x) {
  char* end = nullptr;
  x = std::strtod(s.c_str(), &end);
  return !s.empty() && *end == '\0';
}

// Returns 0 when the arguments are fine, 2 after printing a usage error, -1 for --help.
int parse_args(int argc, char** argv, Args& args) {
  auto usage_error = [](const std::string& what) {
    std::cerr << "gust_fit_rotor_map: " << what << "\n\n" << kUsage;
    return 2;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](std::string& out) {
      if (i + 1 >= argc) return false;
      out = argv[++i];
      return true;
    };
    std::string v;
    if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      return -1;
    } else if (a == "--plain") {
      args.csv.format = gust::CsvFormat::kPlain;
    } else if (a == "--rcbenchmark") {
      args.csv.format = gust::CsvFormat::kRcbenchmark;
    } else if (a == "--steady-state") {
      args.fit.steady_state = true;
    } else if (a.rfind("--steady-state=", 0) == 0) {
      args.fit.steady_state = true;
      if (!parse_double(a.substr(15), args.fit.steady_state_options.settle_time_s))
        return usage_error("--steady-state=S needs a number of seconds");
    } else if (a == "--settle-samples") {
      double n = 0;
      if (!value(v) || !parse_double(v, n) || n < 0 || n != std::floor(n))
        return usage_error("--settle-samples needs a non-negative integer");
      args.fit.steady_state_options.settle_samples = static_cast<std::size_t>(n);
    } else if (a == "--pwm-range") {
      if (!value(v) || !parse_pair(v, args.csv.pwm.min_us, args.csv.pwm.max_us))
        return usage_error("--pwm-range needs MIN:MAX, e.g. 1000:2000");
    } else if (a == "--command-range") {
      if (!value(v) || !parse_pair(v, args.fit.command_min, args.fit.command_max))
        return usage_error("--command-range needs LO:HI, e.g. 0:0.8");
    } else if (a == "--command-unit") {
      if (!value(v)) return usage_error("--command-unit needs a value");
      if (v == "auto") args.csv.command_unit = gust::CommandUnit::kAuto;
      else if (v == "normalized") args.csv.command_unit = gust::CommandUnit::kNormalized;
      else if (v == "pwm") args.csv.command_unit = gust::CommandUnit::kPwmMicroseconds;
      else if (v == "percent") args.csv.command_unit = gust::CommandUnit::kPercent;
      else return usage_error("--command-unit: auto, normalized, pwm or percent");
    } else if (a == "--thrust-sign") {
      if (!value(v)) return usage_error("--thrust-sign needs a value");
      if (v == "auto") args.csv.thrust_sign = gust::SignConvention::kAuto;
      else if (v == "logged") args.csv.thrust_sign = gust::SignConvention::kAsLogged;
      else if (v == "negated") args.csv.thrust_sign = gust::SignConvention::kNegated;
      else return usage_error("--thrust-sign: auto, logged or negated");
    } else if (a == "--voltage-terms") {
      if (!value(v)) return usage_error("--voltage-terms needs a value");
      if (v == "auto") args.fit.voltage_terms = gust::VoltageTerms::kAuto;
      else if (v == "fit") args.fit.voltage_terms = gust::VoltageTerms::kFit;
      else if (v == "none") args.fit.voltage_terms = gust::VoltageTerms::kNone;
      else return usage_error("--voltage-terms: auto, fit or none");
    } else if (a == "--no-monotonic") {
      args.fit.monotonic = false;
    } else if (a == "--no-torque") {
      args.fit.fit_torque = false;
    } else if (a == "--output") {
      if (!value(args.output)) return usage_error("--output needs a file name");
    } else if (a == "--cpp") {
      args.cpp = true;
    } else if (!a.empty() && a[0] == '-') {
      return usage_error("unknown option '" + a + "'");
    } else if (args.input.empty()) {
      args.input = a;
    } else {
      return usage_error("more than one input file");
    }
  }
  if (args.input.empty()) return usage_error("no input file");
  const gust::Validation vc = args.csv.validate();
  if (!vc) return usage_error(std::string(vc.message()));
  const gust::Validation vf = args.fit.validate();
  if (!vf) return usage_error(std::string(vf.message()));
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
  if (fit.torque_fitted && fit.torque.r_squared < 0.5)
    std::cout << "warning: the torque fit explains little of the measured torque (R^2 = "
              << fit.torque.r_squared << "): the torque signal is near the load cell's noise\n";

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
    std::ostringstream src;
    src << "fitted by gust_fit_rotor_map from " << args.input << " (" << fit.thrust.n
        << " points, thrust RMS " << fit.thrust.rms << " N)";
    gust::write_rotor_map(out, map, {src.str()});
    if (!out) {
      std::cerr << "gust_fit_rotor_map: error writing '" << args.output << "'\n";
      return 1;
    }
    std::cout << "wrote " << args.output << "\n";
  }
  return 0;
}
