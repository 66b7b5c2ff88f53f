// Tests of the simulator's truth side and of closed-loop runs: open-loop hover at the computed
// hover command, angular-momentum conservation, free fall, ground contact, determinism of the
// scenario runner (byte-identical CSV), and a closed-loop hover under the simulated attitude
// controller with mocap noise.
#include <catch2/catch.hpp>

#include <cmath>
#include <sstream>

#include "gust/control/pid.hpp"
#include "gust/sim/scenarios.hpp"
#include "gust/sim/attitude_controller.hpp"
#include "gust/sim/simulator.hpp"

using Sim = gust::sim::Simulator<4>;

namespace {
gust::RigidBodyState<double> at(double x, double y, double z) {
  gust::RigidBodyState<double> s;
  s.p_W = Eigen::Vector3d(x, y, z);
  return s;
}
Sim::Commands hover_command(const Sim& sim, double voltage) {
  Sim::Commands u;
  const auto& v = sim.params().vehicle;
  for (int i = 0; i < 4; ++i) u(i) = v.rotor_map[i].command_for_thrust(v.weight() / 4, voltage).command;
  return u;
}
}  // namespace

TEST_CASE("open-loop hover at the computed hover command drifts < 1 mm in 10 s", "[sim]") {
  Sim sim(Sim::Params{});
  sim.reset(at(0, 0, 1.5), 1);
  const Eigen::Vector3d p0 = sim.truth().state.p_W;
  const double v0 = sim.truth().voltage;
  for (int k = 0; k < 10000; ++k) {
    sim.set_commands(hover_command(sim, sim.truth().voltage));  // perfect voltage sensor
    sim.step();
  }
  INFO("drift " << (sim.truth().state.p_W - p0).norm() * 1e3 << " mm, voltage " << v0 << " -> " << sim.truth().voltage);
  REQUIRE((sim.truth().state.p_W - p0).norm() < 1e-3);
  REQUIRE(sim.truth().voltage < v0);  // the battery sags/discharges while hovering
  REQUIRE(sim.truth().state.q_W_B.angularDistance(Eigen::Quaterniond::Identity()) < 1e-6);
}

TEST_CASE("torque-free rotation conserves angular momentum, free fall is g t^2 / 2", "[sim]") {
  Sim::Params p;
  p.ground_contact = false;
  Sim sim(p);
  auto s0 = at(0, 0, 100);
  s0.omega_B = Eigen::Vector3d(1.5, -2.0, 0.7);
  sim.reset(s0, 1, Sim::RotorStart::kStopped);
  sim.set_commands(Sim::Commands::Zero());
  const auto L = [&] { return Eigen::Vector3d(sim.truth().state.q_W_B * (sim.body().inertia() * sim.truth().state.omega_B)); };
  const Eigen::Vector3d L0 = L();
  for (int k = 0; k < 10000; ++k) sim.step();
  REQUIRE((L() - L0).norm() / L0.norm() < 1e-6);
  const double t = sim.truth().t;
  REQUIRE(t == Approx(10.0).epsilon(1e-12));
  REQUIRE(sim.truth().state.p_W.z() == Approx(100.0 - 0.5 * 9.81 * t * t).epsilon(1e-10));
  REQUIRE(sim.truth().state.v_W.z() == Approx(-9.81 * t).epsilon(1e-10));
}

TEST_CASE("ground contact: the vehicle rests on the ground and lifts off with thrust", "[sim]") {
  Sim sim(Sim::Params{});
  sim.reset(at(0, 0, 0.5), 1, Sim::RotorStart::kStopped);
  sim.set_commands(Sim::Commands::Zero());
  for (int k = 0; k < 2000; ++k) sim.step();
  REQUIRE(sim.truth().on_ground);
  REQUIRE(sim.truth().state.p_W.z() == Approx(sim.params().gear_height));
  REQUIRE(sim.truth().state.v_W.norm() == 0.0);
  REQUIRE(sim.touchdown_speed() == Approx(std::sqrt(2 * 9.81 * (0.5 - 0.08))).epsilon(0.01));
  // Idle thrust keeps it down; full thrust lifts it off.
  sim.set_commands(Sim::Commands::Constant(0.3));
  for (int k = 0; k < 500; ++k) sim.step();
  REQUIRE(sim.truth().on_ground);
  sim.set_commands(Sim::Commands::Constant(0.9));
  for (int k = 0; k < 500; ++k) sim.step();
  REQUIRE_FALSE(sim.truth().on_ground);
  REQUIRE(sim.truth().state.p_W.z() > 0.1);
}

TEST_CASE("scenario runs are deterministic: same seed, byte-identical CSV", "[sim]") {
  auto scenario = gust::sim::weight_drop_scenario(gust::sim::StateSensorParams::mocap(), 1.0, 2.0);
  const auto run = [&](std::uint64_t seed) {
    gust::PidPositionController<double> pid;
    std::ostringstream csv;
    gust::sim::RunOptions opt;
    opt.seed = seed;
    opt.csv = &csv;
    opt.keep_trace = false;
    gust::sim::run_scenario<4>(scenario, pid, nullptr, opt);
    return csv.str();
  };
  const std::string a = run(7), b = run(7), c = run(8);
  REQUIRE(a.size() > 1000);
  REQUIRE(a == b);
  REQUIRE(a != c);
  REQUIRE(a.substr(0, a.find('\n')).find("f_ext_true_z") != std::string::npos);
}

TEST_CASE("closed-loop hover under the simulated attitude controller stays within 1 cm for 30 s", "[sim]") {
  const auto scenario = gust::sim::hover_scenario(30.0, gust::sim::StateSensorParams::mocap());
  gust::PidPositionController<double> pid;
  const auto result = gust::sim::run_scenario<4>(scenario, pid, nullptr);
  double worst = 0.0;
  for (const auto& row : result.trace) worst = std::max(worst, (row.truth.p_W - scenario.initial.p_W).norm());
  INFO("max deviation " << worst * 100 << " cm");
  REQUIRE(worst < 0.01);
  REQUIRE(result.controller_errors == 0);
}

TEST_CASE("attitude controller tracks a roll step without overshoot", "[sim]") {
  Sim::Params p;
  p.ground_contact = false;
  Sim sim(p);
  sim.reset(at(0, 0, 10), 1);
  gust::sim::AttitudeController<4> att(p.vehicle, gust::sim::AttitudeControllerParams{});
  gust::AttitudeThrustSetpoint<double> sp;
  sp.thrust = p.vehicle.weight();
  const double ref = 10 * M_PI / 180;
  double t63 = -1, t90 = -1, peak = 0;
  for (int k = 0; k < 3000; ++k) {
    const double t = k * 1e-3;
    sp.q_W_B = t >= 0.5 ? gust::quaternion_from_euler(Eigen::Vector3d(ref, 0, 0)) : Eigen::Quaterniond::Identity();
    if (k % 2 == 0) {
      Sim::Commands u;
      REQUIRE(gust::is_ok(att.update(sim.truth().state.q_W_B, sim.truth().state.omega_B, sp, sim.truth().voltage, &u)));
      sim.set_commands(u);
    }
    sim.step();
    const double r = gust::euler_from_quaternion(sim.truth().state.q_W_B)(0) / ref;
    peak = std::max(peak, r);
    if (t >= 0.5 && t63 < 0 && r >= 0.632) t63 = t - 0.5;
    if (t >= 0.5 && t90 < 0 && r >= 0.9) t90 = t - 0.5;
  }
  INFO("t63 " << t63 << " s, t90 " << t90 << " s, peak " << peak);
  REQUIRE(t63 > 0.10);
  REQUIRE(t63 < 0.25);
  REQUIRE(t90 < 0.35);
  REQUIRE(peak < 1.02);
  const double final_roll = gust::euler_from_quaternion(sim.truth().state.q_W_B)(0);
  REQUIRE(final_roll == Approx(ref).epsilon(0.01));
  // A NaN setpoint is rejected and the last commands are held.
  sp.thrust = std::numeric_limits<double>::quiet_NaN();
  Sim::Commands u;
  REQUIRE(att.update(sim.truth().state.q_W_B, sim.truth().state.omega_B, sp, sim.truth().voltage, &u) ==
          gust::Status::kNanInput);
  REQUIRE(gust::all_finite(u));
}
