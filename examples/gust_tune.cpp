// gust_tune: fits the disturbance filter's noise to a flight log by maximising the likelihood of
// its measurement innovations (replay_run.hpp, innovation_likelihood): the measurement σ of each
// group (position, velocity, attitude, rates; one σ for the three axes), the force and torque
// random walks and the velocity and rate process noise, as a coordinate search on their logarithms from the --grade preset. Reports each
// fitted value with an uncertainty from the curvature of the log-likelihood (one parameter at a
// time, the others held: a lower bound when they correlate), the NIS per group before and after,
// and, given the true force (--truth, a simulator log), the RMS force error and NEES before and
// after and against a grid of hand tunings. Writes a tuning file gust_replay --tuning reads.
//
//   gust_tune flight.ulg --vehicle vehicle.yaml --out tuning.yaml
//
// Exit status: 0 fitted, 1 unreadable input or failed write, 2 bad usage.
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/cli.hpp"
#include "replay/replay_files.hpp"
#include "replay/replay_run.hpp"

namespace {

constexpr int kParams = 8;
const char* const kNames[kParams] = {"meas_sigma_pos", "meas_sigma_vel", "meas_sigma_att", "meas_sigma_rate",
                                     "force_accel_density", "torque_accel_density", "sigma_vel", "sigma_rate"};
// The search stays inside these (natural units): a parameter the log does not support (no
// external torque at all, say) runs to its bound, which the report says, rather than to the
// edge of what the filter's validation accepts.
const double kLower[kParams] = {1e-5, 1e-5, 1e-6, 1e-6, 1e-3, 1e-3, 1e-4, 1e-4};
const double kUpper[kParams] = {1e2, 1e2, 1.0, 10.0, 50.0, 1e3, 10.0, 10.0};

using Theta = std::array<double, kParams>;  // natural logarithms of the parameters

Theta theta_of(const gust::DisturbanceFilterConfig<double>& t) {
  return {std::log(t.meas_sigma_pos.mean()), std::log(t.meas_sigma_vel.mean()), std::log(t.meas_sigma_att.mean()),
          std::log(t.meas_sigma_rate.mean()), std::log(t.force_accel_density), std::log(t.torque_accel_density),
          std::log(t.sigma_vel), std::log(t.sigma_rate)};
}

gust::DisturbanceFilterConfig<double> tuning_of(gust::DisturbanceFilterConfig<double> t, const Theta& th) {
  t.meas_sigma_pos.setConstant(std::exp(th[0]));
  t.meas_sigma_vel.setConstant(std::exp(th[1]));
  t.meas_sigma_att.setConstant(std::exp(th[2]));
  t.meas_sigma_rate.setConstant(std::exp(th[3]));
  t.force_accel_density = std::exp(th[4]);
  t.torque_accel_density = std::exp(th[5]);
  t.sigma_vel = std::exp(th[6]);
  t.sigma_rate = std::exp(th[7]);
  return t;
}

struct Truth {
  std::string path;
  double rms = 0, nees = 0;
};

}  // namespace

int main(int argc, char** argv) {
  std::string input, vehicle, grade = "mocap", csv_config, input_kind = "esc", out = "tuning.yaml", truth;
  int max_evals = 400;
  double settle = 5.0;
  CLI::App app{"Fits the disturbance filter's noise densities to a flight log (innovation likelihood).", "gust_tune"};
  app.add_option("LOG", input, "flight log: .ulg or .csv (with --csv-config)")->required();
  app.add_option("--vehicle", vehicle, "vehicle file (YAML)");
  app.add_option("--grade", grade, "the preset the search starts from")->check(CLI::IsMember({"mocap", "rtk_gps_ins", "gps_ins"}));
  app.add_option("--csv-config", csv_config, "column mapping of a CSV log (YAML)");
  app.add_option("--input", input_kind, "front-end input of a ULog: esc, wrench, normalized")
      ->check(CLI::IsMember({"esc", "wrench", "normalized"}));
  app.add_option("--out", out, "tuning file to write (YAML)");
  app.add_option("--truth", truth, "true external force t,f_x,f_y,f_z (a simulator log): RMS error and NEES before/after");
  app.add_option("--settle", settle, "seconds at the start left out of the --truth comparison")->check(CLI::Range(0.0, 1e6));
  app.add_option("--max-evals", max_evals, "likelihood evaluations of the search")->check(CLI::Range(10, 100000));
  const int parsed = gust_examples::parse_or_usage(app, argc, argv, "gust_tune");
  if (parsed != 0) return parsed < 0 ? 0 : parsed;
  try {
    gust_examples::ReplayJob job;
    job.vehicle = gust_examples::load_vehicle(vehicle);
    const gust::SensorGrade g = gust_examples::grade_by_name(grade);
    job.tuning = gust_examples::load_tuning("", g);
    gust::io::ReplayLog log;
    if (!csv_config.empty()) {
      log = gust_examples::load_csv_log(input, csv_config, job.vehicle.rotors);
    } else {
      gust::io::Px4ReplayOptions o;
      o.input = input_kind == "wrench" ? gust::io::ReplayInput::kWrench
                : input_kind == "normalized" ? gust::io::ReplayInput::kNormalized
                                             : gust::io::ReplayInput::kEscNormalized;
      o.rotors = job.vehicle.rotors;
      o.thrust_max = job.vehicle.thrust_max;
      o.torque_max = job.vehicle.torque_max;
      std::vector<std::string> notes;
      log = gust_examples::load_ulog_log(input, o, notes);
    }
    const auto base = job.tuning;
    int evals = 0;
    const auto L = [&](const Theta& th) {
      ++evals;
      gust_examples::ReplayJob j = job;
      j.tuning = tuning_of(base, th);
      if (!j.tuning.validate().ok()) return -1e300;
      const auto r = gust_examples::innovation_likelihood(log, j);
      return r.ok ? r.log_likelihood : -1e300;
    };
    Theta th = theta_of(base);
    const Theta th0 = th;
    double best = L(th);
    const double l0 = best;
    // Coordinate search on the logarithms: each parameter up and down by `step`; the step halves
    // when no move improves.
    for (double step = std::log(4.0); step > 0.01 && evals < max_evals; ) {
      bool moved = false;
      for (int i = 0; i < kParams && evals < max_evals; ++i)
        for (const double s : {step, -step}) {
          Theta t = th;
          double& x = t[static_cast<std::size_t>(i)];
          x = std::min(std::max(x + s, std::log(kLower[i])), std::log(kUpper[i]));
          if (x == th[static_cast<std::size_t>(i)]) continue;
          const double l = L(t);
          if (l > best) {
            best = l, th = t, moved = true;
            break;
          }
        }
      if (!moved) step *= 0.5;
    }
    // Uncertainty of each log-parameter from the curvature of the log-likelihood.
    Theta sd{};
    const double h = 0.05;
    for (int i = 0; i < kParams; ++i) {
      Theta a = th, b = th;
      a[static_cast<std::size_t>(i)] += h, b[static_cast<std::size_t>(i)] -= h;
      const double c = (L(a) + L(b) - 2.0 * best) / (h * h);
      sd[static_cast<std::size_t>(i)] = c < 0 ? 1.0 / std::sqrt(-c) : INFINITY;
    }
    gust_examples::ReplayJob before = job, after = job;
    before.tuning = tuning_of(base, th0);
    after.tuning = tuning_of(base, th);
    const auto lb = gust_examples::innovation_likelihood(log, before), la = gust_examples::innovation_likelihood(log, after);
    std::vector<std::string> lines;
    char b[256];
    std::snprintf(b, sizeof b, "gust_tune on %s: %zu steps, %d likelihood evaluations, log-likelihood %.1f -> %.1f",
                  input.c_str(), la.steps, evals, l0, best);
    lines.push_back(b);
    for (int i = 0; i < kParams; ++i) {
      const double v = std::exp(th[static_cast<std::size_t>(i)]), s = sd[static_cast<std::size_t>(i)];
      const bool bound = v <= kLower[i] * 1.0001 || v >= kUpper[i] * 0.9999;
      if (bound)
        std::snprintf(b, sizeof b, "%-21s %.5g (at the search bound: the log does not determine it); start %.5g",
                      kNames[i], v, std::exp(th0[static_cast<std::size_t>(i)]));
      else
        std::snprintf(b, sizeof b, "%-21s %.5g (x/ %.3f, i.e. %.5g .. %.5g); start %.5g", kNames[i], v, std::exp(s),
                      v / std::exp(s), v * std::exp(s), std::exp(th0[static_cast<std::size_t>(i)]));
      lines.push_back(b);
    }
    const char* groups[4] = {"position", "velocity", "attitude", "rates"};
    for (int gi = 0; gi < 4; ++gi) {
      std::snprintf(b, sizeof b, "NIS/dof %-8s before %.3f after %.3f", groups[gi], lb.nis_mean[static_cast<std::size_t>(gi)],
                    la.nis_mean[static_cast<std::size_t>(gi)]);
      lines.push_back(b);
    }
    if (!truth.empty()) {
      const auto score = [&](const gust::DisturbanceFilterConfig<double>& t, double& rms, double& nees) {
        gust_examples::ReplayJob j = job;
        j.tuning = t;
        const auto r = gust_examples::run_replay(log, j);
        std::size_t matched = 0;
        const double t0 = log.pos_vel.empty() ? 0.0 : log.pos_vel.t.front();
        gust_examples::compare_force(truth, r.rows, matched, rms, nees, t0 + settle);
        if (matched == 0) throw std::runtime_error(truth + ": no time matches the log's");
      };
      double rb, nb, ra, na;
      score(before.tuning, rb, nb);
      score(after.tuning, ra, na);
      std::snprintf(b, sizeof b, "force vs truth: RMS %.4f N, NEES/dof %.2f before; RMS %.4f N, NEES/dof %.2f after",
                    rb, nb, ra, na);
      lines.push_back(b);
      // A grid of hand tunings: each preset with the force random walk from 0.1 to 3.2 m/s^2/sqrt(s).
      double best_grid = INFINITY;
      std::string best_name;
      for (const auto pg : {gust::SensorGrade::kMocap, gust::SensorGrade::kRtkGpsIns, gust::SensorGrade::kGpsIns})
        for (const double fd : {0.1, 0.2, 0.4, 0.8, 1.6, 3.2}) {
          auto t = gust::disturbance_tuning<double>(pg);
          t.force_accel_density = fd;
          double r, n;
          score(t, r, n);
          std::snprintf(b, sizeof b, "  grid %-11s force_accel_density %.1f: RMS %.4f N, NEES/dof %.2f", gust::to_string(pg), fd, r, n);
          lines.push_back(b);
          if (r < best_grid) best_grid = r, best_name = b;
        }
      std::snprintf(b, sizeof b, "fitted RMS %.4f N vs best of the grid %.4f N: %s", ra, best_grid,
                    ra <= best_grid ? "no worse" : "WORSE");
      lines.push_back(b);
    }
    for (const auto& l : lines) std::printf("%s\n", l.c_str());
    std::ofstream f(out);
    gust_examples::write_tuning(f, after.tuning, g, lines);
    if (!gust_examples::close_written(f)) {
      std::fprintf(stderr, "gust_tune: error writing %s\n", out.c_str());
      return 1;
    }
    std::printf("wrote %s\n", out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gust_tune: %s\n", e.what());
    return 1;
  }
  return 0;
}
