// The MPC in closed loop with the truth simulator (gust/sim): the Hummingbird preset flies the
// 1 m position step overdamped (like the PID baseline), stays finite and returns kOk, and the
// landing through the 10 m/s gust deviates less with disturbance compensation (oracle force)
// than without, for the plain and the soft-constrained MPC.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>

#include "gust/mpc/mpc_controller.hpp"
#include "gust/sim/metrics.hpp"
#include "gust/sim/scenarios.hpp"

namespace {

gust::mpc::MpcControllerConfig<double> preset(bool soft, bool feedforward) {
  gust::mpc::MpcControllerConfig<double> c;  // MpcConfig::hummingbird(), RTI
  c.ocp.soft.enabled = soft;
  c.disturbance_feedforward = feedforward;
  return c;
}

template <typename T>
struct Tag {
  using type = T;
};

bool trace_finite(const std::vector<gust::sim::TraceRow<4>>& trace) {
  for (const auto& r : trace)
    if (!r.truth.p_W.allFinite() || !r.truth.v_W.allFinite()) return false;
  return true;
}

}  // namespace

TEST_CASE("mpc closed loop: 1 m step along x is overdamped", "[mpc][closed_loop]") {
  gust::mpc::MpcController<double> mpc(preset(false, false));
  const auto scenario = gust::sim::position_step_scenario('x', 1.0);
  const auto r = gust::sim::run_scenario<4>(scenario, mpc, nullptr);
  // The set point jumps at t = 1 s (no preview: the step the PID sees too).
  const auto f = gust::sim::step_figures(r.trace, 0, 1.0, 1.0);
  std::printf("MPC step x: rise %.3f s, t90 %.2f s, overshoot %.2f %%, final x %.3f m, controller "
              "non-ok calls %d\n",
              f.rise_time, f.t90, 100 * f.overshoot, r.trace.back().truth.p_W(0), r.controller_errors);
  CHECK(trace_finite(r.trace));
  CHECK(r.controller_errors == 0);
  CHECK(f.overshoot <= 0.015);  // the tuning criterion of docs/control.md, "Tunings"
  // The rise the tuning reaches (0.515 s); a regression of more than 10 % fails.
  CHECK(f.rise_time < 0.57);
  // It does arrive: within 2 % of the target by the end.
  CHECK(std::abs(r.trace.back().truth.p_W(0) - r.trace.back().reference.p_W(0)) < 0.02);
}

TEST_CASE("mpc closed loop: compensation reduces the 10 m/s gust deviation", "[mpc][closed_loop]") {
  const auto scenario = gust::sim::gust_landing_scenario(10.0);
  auto run = [&scenario](auto tag) {
    using Controller = typename decltype(tag)::type;
    constexpr bool soft = Controller::kSoft;
    double dev[2] = {0, 0};
    for (int comp = 0; comp < 2; ++comp) {
      Controller mpc(preset(soft, comp == 1));
      gust::sim::OracleEstimator<4> oracle;
      const auto r = gust::sim::run_scenario<4>(scenario, mpc, comp ? &oracle : nullptr);
      CHECK(trace_finite(r.trace));
      CHECK(r.controller_errors == 0);
      dev[comp] = gust::sim::max_horizontal_deviation(r.trace);
    }
    std::printf("MPC%s gust landing 10 m/s: %.1f cm without, %.1f cm with compensation\n",
                soft ? " + slack" : "", 100 * dev[0], 100 * dev[1]);
    CHECK(dev[1] < 0.5 * dev[0]);
  };
  run(Tag<gust::mpc::MpcController<double>>{});
  run(Tag<gust::mpc::SoftMpcController<double>>{});
}
