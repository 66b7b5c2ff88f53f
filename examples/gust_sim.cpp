// gust_sim: runs one of the paper's scenarios in gust's simulator with a chosen position
// controller and disturbance estimator, writes every signal to CSV (and optionally an SVG plot),
// and prints the figures of merit.
//
//   gust_sim --scenario gust_landing_10 --controller pid --estimator oracle --out run.csv
//   gust_sim --list
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>

#include "common/setup.hpp"
#include "common/svg_plot.hpp"
#include "gust/sim/metrics.hpp"
#include "gust/sim/scenarios.hpp"

namespace {
void usage(std::FILE* to) {
  std::fprintf(to,
               "usage: gust_sim [--scenario NAME] [--controller pid] [--estimator none|oracle|ekf|ukf]\n"
               "                [--no-feedforward] [--sensor mocap|gps|perfect] [--seed N]\n"
               "                [--out FILE.csv] [--plot FILE.svg] [--list]\n");
}
}  // namespace

int main(int argc, char** argv) {
  std::string scenario_name = "hover", controller = "pid", estimator = "none", sensor = "mocap", out, plot;
  bool feedforward = true;
  unsigned long long seed = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "gust_sim: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--scenario") scenario_name = value();
    else if (a == "--controller") controller = value();
    else if (a == "--estimator") estimator = value();
    else if (a == "--sensor") sensor = value();
    else if (a == "--seed") seed = std::strtoull(value().c_str(), nullptr, 10);
    else if (a == "--out") out = value();
    else if (a == "--plot") plot = value();
    else if (a == "--no-feedforward") feedforward = false;
    else if (a == "--list") {
      for (const auto& n : gust::sim::scenario_names()) std::printf("%s\n", n.c_str());
      return 0;
    } else if (a == "--help" || a == "-h") {
      usage(stdout);
      return 0;
    } else {
      std::fprintf(stderr, "gust_sim: unknown argument '%s'\n", a.c_str());
      usage(stderr);
      return 2;
    }
  }
  try {
    const gust::sim::StateSensorParams sp = gust_examples::sensor_by_name(sensor);
    const auto scenario = gust::sim::scenario_by_name(scenario_name, sp);
    auto ctrl = gust_examples::make_controller(controller, feedforward);
    auto est = gust_examples::make_estimator(estimator, sp, scenario.sim.vehicle);
    std::ofstream csv;
    gust::sim::RunOptions opt;
    opt.seed = seed;
    if (!out.empty()) {
      csv.open(out);
      if (!csv) throw std::runtime_error("cannot write " + out);
      opt.csv = &csv;
    }
    const auto r = gust::sim::run_scenario<4>(scenario, *ctrl, est.get(), opt);
    const auto vz = gust::sim::vertical_error_range(r.trace);
    std::printf("scenario %s (%s), controller %s%s, estimator %s, sensor %s, seed %llu\n", scenario.name.c_str(),
                scenario.description.c_str(), controller.c_str(), feedforward ? "" : " (no feed-forward)",
                estimator.c_str(), sensor.c_str(), seed);
    std::printf("  max horizontal deviation  %.1f cm\n", 100 * gust::sim::max_horizontal_deviation(r.trace));
    std::printf("  max cross-track error     %.1f cm\n", 100 * gust::sim::max_cross_track(r.trace));
    std::printf("  vertical error            %.1f … %.1f cm\n", 100 * vz.first, 100 * vz.second);
    std::printf("  controller / estimator non-ok calls  %d / %d\n", r.controller_errors, r.estimator_errors);
    if (!out.empty()) std::printf("  wrote %s (%zu rows)\n", out.c_str(), r.trace.size());
    if (!plot.empty()) {
      gust_examples::SvgPlot fig(scenario.name + " — " + controller + ", estimator " + estimator);
      auto& pos = fig.add_panel("position error [cm]");
      const char* axes = "xyz";
      const char* colors[] = {"#1f77b4", "#2ca02c", "#d62728"};
      for (int k = 0; k < 3; ++k) {
        gust_examples::Series s{std::string("e_") + axes[k], {}, {}, colors[k]};
        for (const auto& row : r.trace) {
          s.x.push_back(row.t);
          s.y.push_back(100 * (row.truth.p_W(k) - row.reference.p_W(k)));
        }
        pos.series.push_back(s);
      }
      auto& force = fig.add_panel("external force [N]");
      for (int k = 0; k < 3; ++k) {
        gust_examples::Series tr{std::string("f_") + axes[k] + " true", {}, {}, colors[k], true};
        gust_examples::Series es{std::string("f_") + axes[k] + " est.", {}, {}, colors[k]};
        for (const auto& row : r.trace) {
          tr.x.push_back(row.t);
          tr.y.push_back(row.f_ext_true(k));
          es.x.push_back(row.t);
          es.y.push_back(row.estimate.valid ? row.estimate.force_W(k) : NAN);
        }
        force.series.push_back(tr);
        force.series.push_back(es);
      }
      fig.write(plot);
      std::printf("  wrote %s\n", plot.c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gust_sim: %s\n", e.what());
    return 1;
  }
  return 0;
}
