// gust_demo — the main demonstration: vertical landings through the jet of a fan at 3, 10 and
// 12 m/s (the paper's §V-E, Table I), flown by each position controller with and without
// disturbance compensation. Prints the maximum horizontal deviation of every run, the
// improvement over the uncompensated PID baseline, and writes a CSV log and an SVG plot per run.
//
//   gust_demo [--out DIR] [--speeds 3,10,12] [--seed N]
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "common/setup.hpp"
#include "common/svg_plot.hpp"
#include "gust/sim/metrics.hpp"

int main(int argc, char** argv) {
  // By default the logs go into the build tree (GUST_DEMO_OUT_DIR, set by CMake), never into
  // the source checkout.
#ifdef GUST_DEMO_OUT_DIR
  std::string out_dir = GUST_DEMO_OUT_DIR;
#else
  std::string out_dir = "gust_demo_out";
#endif
  std::string speeds_text, seed_text;
  CLI::App app{"Vertical landings through a fan jet (paper Table I), each controller with and without compensation.",
               "gust_demo"};
  app.add_option("--out", out_dir, "directory for the CSV logs and SVG plots")->type_name("DIR");
  app.add_option("--speeds", speeds_text, "jet speeds in m/s (default 3,10,12)")
      ->check(gust_examples::list_in(0.0, 50.0, "--speeds needs numbers in [0, 50] m/s, e.g. 3,10,12"));
  app.add_option("--seed", seed_text, "random seed (default 1)")
      ->check(gust_examples::integer_in(1e18, "--seed needs an integer in [0, 1e18]"));
  const int rc = gust_examples::parse_or_usage(app, argc, argv, "gust_demo");
  if (rc != 0) return rc < 0 ? 0 : rc;
  std::vector<double> speeds = {3.0, 10.0, 12.0};
  if (!speeds_text.empty()) gust_examples::parse_list(speeds_text, 0.0, 50.0, speeds);
  unsigned long long seed = 1;
  if (!seed_text.empty()) gust_examples::parse_count(seed_text, 1e18, seed);
  const auto variants = gust_examples::demo_variants();
  try {
    std::filesystem::create_directories(out_dir);
    std::printf("gust demo: vertical landing at 0.4 m/s through a fan jet; max horizontal deviation [cm]\n");
    std::printf("%-28s", "controller");
    for (double v : speeds) std::printf("  %8.0f m/s      ", v);
    std::printf("\n");
    std::vector<std::vector<double>> dev(variants.size(), std::vector<double>(speeds.size()));
    for (std::size_t s = 0; s < speeds.size(); ++s) {
      const auto scenario = gust_examples::gust_landing_scenario(speeds[s]);
      gust_examples::SvgPlot fig("landing through a " + std::to_string(static_cast<int>(speeds[s])) +
                                 " m/s gust: horizontal error");
      auto& panel = fig.add_panel("x error [cm]");
      const char* colors[] = {"#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};
      for (std::size_t k = 0; k < variants.size(); ++k) {
        auto ctrl = gust_examples::make_controller(variants[k].controller, variants[k].feedforward);
        auto est = gust_examples::make_estimator(variants[k].estimator);
        const std::string stem = out_dir + "/" + scenario.name + "_" + variants[k].label;
        std::ofstream csv(stem + ".csv");
        if (!csv) throw std::runtime_error("cannot write " + stem + ".csv");
        gust::sim::RunOptions opt;
        opt.seed = seed;
        opt.csv = &csv;
        const auto r = gust_examples::run(scenario, *ctrl, est.get(), opt);
        if (!gust_examples::close_written(csv)) throw std::runtime_error("error writing " + stem + ".csv");
        dev[k][s] = gust::sim::max_horizontal_deviation(r.trace);
        gust_examples::Series series{variants[k].label, {}, {}, colors[k % 6]};
        for (const auto& row : r.trace) {
          series.x.push_back(row.t);
          series.y.push_back(100 * (row.truth.p_W.x() - row.reference.p_W.x()));
        }
        panel.series.push_back(series);
      }
      fig.write(out_dir + "/" + scenario.name + ".svg");
    }
    for (std::size_t k = 0; k < variants.size(); ++k) {
      std::printf("%-28s", variants[k].label.c_str());
      for (std::size_t s = 0; s < speeds.size(); ++s)
        std::printf("  %6.1f (%+4.0f %%)   ", 100 * dev[k][s], 100 * (1 - dev[k][s] / dev[0][s]));
      std::printf("\n");
    }
    std::printf("(percentages: improvement over the first row, as in the paper's Table I)\n");
    std::printf("logs and plots in %s/\n", out_dir.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gust_demo: %s\n", e.what());
    return 1;
  }
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    std::fprintf(stderr, "gust_demo: error writing to standard output\n");
    return 1;
  }
  return 0;
}
