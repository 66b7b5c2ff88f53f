// The paper's Table I in the simulator (issue 12): the six configurations (PID, MPC,
// MPC + slack, each without and with compensation by gust's EKF) land through the calibrated
// fan jet at 10 and 12 m/s. Checked: absolute bands in cm around the figures docs/results.md
// reports (10 seeds there; one seed here, so the bands hold that seed's spread), the PID
// baseline at the paper's 17 ± 3 cm at 10 m/s (the jet's calibration target), and the paper's
// ordering — compensation helps each controller, MPC + slack + comp is the best row (within
// 0.1 cm of a tie: below the soft constraint's 5 cm it flies as MPC + comp does), the
// improvements over the PID are at least the paper's, and nothing leaves the path by 1 m.
// The full sweep: `gust_demo --speeds 10,12,3 --seeds 10` (docs/results.md).
#include <catch2/catch.hpp>

#include <array>
#include <cstdio>
#include <memory>

#include "gust/control/pid.hpp"
#include "gust/mpc/mpc_controller.hpp"
#include "gust/sim/filter_estimator.hpp"
#include "gust/sim/metrics.hpp"
#include "gust/sim/scenarios.hpp"

namespace {

enum Row { kPid, kMpc, kSlack, kPidComp, kMpcComp, kSlackComp, kRows };
const char* const kNames[kRows] = {"PID", "MPC", "MPC + slack", "PID + comp", "MPC + comp", "MPC + slack + comp"};

std::unique_ptr<gust::PositionController<double>> controller(int row) {
  const bool comp = row >= kPidComp;
  switch (row % 3) {
    case 0: {
      gust::PidPositionController<double>::Config c;
      c.disturbance_feedforward = comp;
      return std::make_unique<gust::PidPositionController<double>>(c);
    }
    case 1: {
      gust::mpc::MpcControllerConfig<double> c;
      c.disturbance_feedforward = comp;
      return std::make_unique<gust::mpc::MpcController<double>>(c);
    }
    default: {
      auto c = gust::mpc::SoftMpcController<double>::default_config();
      c.disturbance_feedforward = comp;
      return std::make_unique<gust::mpc::SoftMpcController<double>>(c);
    }
  }
}

/// Max horizontal deviation [cm] of each row at `speed`, seed 1.
std::array<double, kRows> table_column(double speed) {
  const auto scenario = gust::sim::gust_landing_scenario(speed);
  std::array<double, kRows> dev{};
  for (int row = 0; row < kRows; ++row) {
    auto ctrl = controller(row);
    gust::sim::EkfEstimator ekf("ekf", scenario.sim.vehicle, gust::sim::tuning_for(scenario.sensor));
    const auto r = gust::sim::run_scenario<4>(scenario, *ctrl, row >= kPidComp ? &ekf : nullptr);
    CHECK(r.controller_errors == 0);
    CHECK(r.trace.back().on_ground);
    dev[static_cast<std::size_t>(row)] = 100 * gust::sim::max_horizontal_deviation(r.trace);
  }
  return dev;
}

void check_column(double speed, const std::array<double, kRows>& dev, const std::array<double, kRows>& lo,
                  const std::array<double, kRows>& hi, const std::array<double, 3>& paper_improvement) {
  for (int row = 0; row < kRows; ++row) {
    const auto i = static_cast<std::size_t>(row);
    std::printf("Table I, %g m/s, %-20s %5.1f cm (%+.0f %% over PID)\n", speed, kNames[row], dev[i],
                100 * (1 - dev[i] / dev[kPid]));
    INFO(speed << " m/s, " << kNames[row] << ": " << dev[i] << " cm");
    CHECK(dev[i] >= lo[i]);
    CHECK(dev[i] <= hi[i]);
    CHECK(dev[i] < 100.0);  // never more than 1 m off the path
  }
  // Compensation helps each controller.
  CHECK(dev[kPidComp] < dev[kPid]);
  CHECK(dev[kMpcComp] < dev[kMpc]);
  CHECK(dev[kSlackComp] < dev[kSlack]);
  // MPC + slack + comp is the best row (a tie with MPC + comp within 0.1 cm allowed).
  for (int row = 0; row < kSlackComp; ++row) CHECK(dev[kSlackComp] <= dev[static_cast<std::size_t>(row)] + 0.1);
  // The improvements over the PID are at least the paper's.
  const auto improvement = [&](Row r) { return 1 - dev[r] / dev[kPid]; };
  CHECK(improvement(kPidComp) >= paper_improvement[0]);
  CHECK(improvement(kMpcComp) >= paper_improvement[1]);
  CHECK(improvement(kSlackComp) >= paper_improvement[2]);
}

}  // namespace

TEST_CASE("Table I at 10 m/s: bands, ordering and the paper's improvements", "[sim][mpc][closed_loop][table1]") {
  const auto dev = table_column(10.0);
  // PID: the calibration target (paper 17 cm, ± 3); the others ± 25 % around docs/results.md.
  check_column(10.0, dev, {14.0, 8.1, 6.7, 5.0, 1.9, 1.9}, {20.0, 13.5, 11.1, 8.3, 3.3, 3.3}, {0.41, 0.53, 0.71});
}

TEST_CASE("Table I at 12 m/s: bands, ordering and the paper's improvements", "[sim][mpc][closed_loop][table1]") {
  const auto dev = table_column(12.0);
  // The paper's PID saw 45 cm here; gust's jet gives ≈ 22 cm (docs/results.md says why).
  check_column(12.0, dev, {17.0, 10.2, 8.1, 6.2, 2.5, 2.5}, {28.0, 17.0, 13.5, 10.4, 4.1, 4.1}, {0.48, 0.62, 0.78});
}
