// gust_demo — the main demonstration: vertical landings through the jet of a fan at 3, 10 and
// 12 m/s (the paper's §V-E, Table I), flown by each position controller with and without
// disturbance compensation. Prints the maximum horizontal deviation of every run, the
// improvement over the uncompensated PID baseline, and writes a CSV log and an SVG plot per run.
//
//   gust_demo [--out DIR] [--speeds 3,10,12] [--seed N]
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/setup.hpp"
#include "common/svg_plot.hpp"
#include "gust/sim/metrics.hpp"
#include "gust/sim/scenarios.hpp"

namespace {
std::vector<double> parse_list(const std::string& s) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(std::atof(item.c_str()));
  return v;
}
}  // namespace

int main(int argc, char** argv) {
  // By default the logs go into the build tree (GUST_DEMO_OUT_DIR, set by CMake), never into
  // the source checkout.
#ifdef GUST_DEMO_OUT_DIR
  std::string out_dir = GUST_DEMO_OUT_DIR;
#else
  std::string out_dir = "gust_demo_out";
#endif
  std::vector<double> speeds = {3.0, 10.0, 12.0};
  unsigned long long seed = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) out_dir = argv[++i];
    else if (a == "--speeds" && i + 1 < argc) speeds = parse_list(argv[++i]);
    else if (a == "--seed" && i + 1 < argc) seed = std::strtoull(argv[++i], nullptr, 10);
    else {
      std::fprintf(stderr, "usage: gust_demo [--out DIR] [--speeds 3,10,12] [--seed N]\n");
      return 2;
    }
  }
  const auto variants = gust_examples::demo_variants();
  try {
    std::filesystem::create_directories(out_dir);
    std::printf("gust demo: vertical landing at 0.4 m/s through a fan jet; max horizontal deviation [cm]\n");
    std::printf("%-28s", "controller");
    for (double v : speeds) std::printf("  %8.0f m/s      ", v);
    std::printf("\n");
    std::vector<std::vector<double>> dev(variants.size(), std::vector<double>(speeds.size()));
    for (std::size_t s = 0; s < speeds.size(); ++s) {
      const auto scenario = gust::sim::gust_landing_scenario(speeds[s]);
      gust_examples::SvgPlot fig("landing through a " + std::to_string(static_cast<int>(speeds[s])) +
                                 " m/s gust: horizontal error");
      auto& panel = fig.add_panel("x error [cm]");
      const char* colors[] = {"#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};
      for (std::size_t k = 0; k < variants.size(); ++k) {
        auto ctrl = gust_examples::make_controller(variants[k].controller, variants[k].feedforward);
        auto est = gust_examples::make_estimator(variants[k].estimator);
        const std::string stem = out_dir + "/" + scenario.name + "_" + variants[k].label;
        std::ofstream csv(stem + ".csv");
        gust::sim::RunOptions opt;
        opt.seed = seed;
        opt.csv = &csv;
        const auto r = gust::sim::run_scenario<4>(scenario, *ctrl, est.get(), opt);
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
  return 0;
}
