// Tests of gust/model/vehicle.hpp: presets (geometry, spins, the Hummingbird's derived
// hover command and voltage scaling), validation naming each bad field, the hover
// allocation matrix, and float instantiation.
#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>
#include <limits>
#include <string>

#include "gust/model/mixer.hpp"
#include "gust/model/vehicle.hpp"
#include "mixer_fixtures.hpp"

template struct gust::VehicleParams<float, 4>;
template struct gust::VehicleParams<double, 4>;
template struct gust::VehicleParams<double, 6>;

namespace {
std::string message_of(const gust::VehicleParams<double, 4>& p) { return std::string(p.validate().message()); }
bool contains(std::string_view s, std::string_view what) { return s.find(what) != std::string::npos; }
}  // namespace

TEST_CASE("Hummingbird preset: values, hover command and voltage scaling", "[model][vehicle]") {
  const auto p = gust::hummingbird_700g();
  INFO(p.validate().message());
  REQUIRE(p.validate().ok());
  REQUIRE(p.mass == 0.70);
  REQUIRE(p.inertia.diagonal() == Eigen::Vector3d(0.007, 0.007, 0.012));
  REQUIRE(p.voltage_nominal == 11.1);
  // RotorS hummingbird layout: front, left, back, right at 0.17 m, 0.01 m above the CoM.
  REQUIRE(p.rotor_position_B.col(0) == Eigen::Vector3d(0.17, 0.0, 0.01));
  REQUIRE(p.rotor_position_B.col(1) == Eigen::Vector3d(0.0, 0.17, 0.01));
  REQUIRE(p.rotor_position_B.col(2) == Eigen::Vector3d(-0.17, 0.0, 0.01));
  REQUIRE(p.rotor_position_B.col(3) == Eigen::Vector3d(0.0, -0.17, 0.01));
  REQUIRE(p.rotor_spin[0] == gust::RotorSpin::kCw);
  REQUIRE(p.rotor_spin[1] == gust::RotorSpin::kCcw);
  REQUIRE(p.rotor_spin[2] == gust::RotorSpin::kCw);
  REQUIRE(p.rotor_spin[3] == gust::RotorSpin::kCcw);

  const auto& m = p.rotor_map[0];
  const double f_hover = p.weight() / 4.0;
  const double u_nom = m.command_for_thrust(f_hover, 11.1).command;
  const double u_full = m.command_for_thrust(f_hover, 12.6).command;
  const double u_empty = m.command_for_thrust(f_hover, 10.5).command;
  const double t_w = 4.0 * m.max_thrust(11.1) / p.weight();
  std::cout << "[hummingbird_700g] hover command " << u_nom << " at 11.1 V, " << u_full
            << " at 12.6 V, " << u_empty << " at 10.5 V; max thrust per rotor "
            << m.max_thrust(10.5) << " / " << m.max_thrust(11.1) << " / " << m.max_thrust(12.6)
            << " N; thrust/weight " << t_w << " at 11.1 V\n";
  REQUIRE(u_nom > 0.50);
  REQUIRE(u_nom < 0.60);
  REQUIRE(u_full < u_nom);   // a fresh battery needs less command
  REQUIRE(u_empty > u_nom);
  REQUIRE(m.max_thrust(12.6) > m.max_thrust(11.1));
  REQUIRE(m.max_thrust(11.1) == Approx(8.54858e-6 * 838.0 * 838.0).epsilon(1e-12));
  REQUIRE(m.torque(0.7, 11.9) == Approx(0.016 * m.thrust(0.7, 11.9)).epsilon(1e-12));

  // Allocation matrix at hover: rows 1, y, −x, σκ with κ = 0.016 m (linear torque map).
  const Eigen::Matrix4d A = p.allocation_matrix();
  Eigen::Matrix4d expected;
  expected << 1, 1, 1, 1,
              0, 0.17, 0, -0.17,
              -0.17, 0, 0.17, 0,
              0.016, -0.016, 0.016, -0.016;
  REQUIRE(A.isApprox(expected, 1e-12));
}

TEST_CASE("quad-X, quad-+ and hexa presets", "[model][vehicle]") {
  const auto map = gust::hummingbird_rotor_map();
  const Eigen::Matrix3d J = Eigen::Vector3d(0.01, 0.012, 0.02).asDiagonal();
  const auto x = gust::quad_x(1.0, 0.2, J, map, 11.1);
  REQUIRE(x.validate().ok());
  const double d = 0.2 / std::sqrt(2.0);
  REQUIRE(x.rotor_position_B.col(0).isApprox(Eigen::Vector3d(d, d, 0), 1e-15));    // front-left
  REQUIRE(x.rotor_position_B.col(1).isApprox(Eigen::Vector3d(-d, d, 0), 1e-15));   // rear-left
  REQUIRE(x.rotor_position_B.col(2).isApprox(Eigen::Vector3d(-d, -d, 0), 1e-15));  // rear-right
  REQUIRE(x.rotor_position_B.col(3).isApprox(Eigen::Vector3d(d, -d, 0), 1e-15));   // front-right
  // PX4 quad-X spins: front-right and rear-left counter-clockwise.
  REQUIRE(x.rotor_spin[3] == gust::RotorSpin::kCcw);
  REQUIRE(x.rotor_spin[1] == gust::RotorSpin::kCcw);
  REQUIRE(x.rotor_spin[0] == gust::RotorSpin::kCw);

  const auto plus = gust::quad_plus(1.0, 0.2, J, map, 11.1);
  REQUIRE(plus.validate().ok());
  REQUIRE(plus.rotor_position_B.col(1) == Eigen::Vector3d(0, 0.2, 0));

  const auto hexa = gust::regular_multirotor<double, 6>(1.5, 0.25, J, map, 11.1, 0.0,
                                                         gust::RotorSpin::kCcw);
  INFO(hexa.validate().message());
  REQUIRE(hexa.validate().ok());
  int spin_sum = 0;
  for (auto s : hexa.rotor_spin) spin_sum += gust::reaction_torque_sign(s);
  REQUIRE(spin_sum == 0);
  REQUIRE(gust::reaction_torque_sign(gust::RotorSpin::kCcw) == -1);
  REQUIRE(gust::reaction_torque_sign(gust::RotorSpin::kCw) == 1);
}

TEST_CASE("vehicle validation names the bad field", "[model][vehicle]") {
  const auto good = gust::hummingbird_700g();
  REQUIRE(contains(gust::VehicleParams<double, 4>{}.validate().message(), "vehicle.mass must be > 0"));

  auto p = good;
  p.mass = -1;
  REQUIRE(contains(message_of(p), "vehicle.mass must be > 0"));
  p.mass = std::numeric_limits<double>::quiet_NaN();
  REQUIRE(contains(message_of(p), "vehicle.mass"));

  p = good;
  p.inertia(0, 1) = 0.001;
  REQUIRE(contains(message_of(p), "vehicle.inertia must be symmetric"));
  p = good;
  p.inertia(2, 2) = -0.01;
  REQUIRE(contains(message_of(p), "vehicle.inertia must be positive definite"));
  p = good;
  p.inertia = Eigen::Vector3d(0.001, 0.001, 0.012).asDiagonal();
  REQUIRE(contains(message_of(p), "vehicle.inertia must satisfy the triangle inequality"));
  p = good;
  p.inertia(1, 1) = std::numeric_limits<double>::infinity();
  REQUIRE(contains(message_of(p), "vehicle.inertia[4] must be finite"));

  p = good;
  p.rotor_position_B.col(3) = p.rotor_position_B.col(1);
  REQUIRE(contains(message_of(p), "vehicle.rotor_position_B[1] must not coincide with rotor 3"));

  p = good;
  p.rotor_map[2].a(1) = -5.0;
  REQUIRE(contains(message_of(p), "vehicle.rotor_map[2].thrust must be strictly increasing"));

  p = good;
  p.command_min = 0.6;
  p.command_max = 0.4;
  REQUIRE(contains(message_of(p), "vehicle.command_min must be < vehicle.command_max"));
  p = good;
  p.command_max = 1.2;
  REQUIRE(contains(message_of(p), "vehicle.command_max must be in [0, 1]"));

  p = good;
  p.voltage_nominal = 14.8;
  REQUIRE(contains(message_of(p), "vehicle.voltage_nominal must lie in the valid voltage range of rotor_map[0]"));

  p = good;
  p.pwm.max_us = 900;
  REQUIRE(contains(message_of(p), "vehicle.pwm.min_us must be < pwm.max_us"));

  p = good;
  p.mass = 3.0;  // 29.4 N > 4 × 6.0 N
  REQUIRE(contains(message_of(p), "vehicle.rotor_map cannot hover"));

  // All rotors spinning the same way: no yaw authority.
  p = good;
  p.rotor_spin.fill(gust::RotorSpin::kCcw);
  REQUIRE(contains(message_of(p), "vehicle.allocation_matrix must have full rank 4"));
  // All rotors on the x axis: no roll authority.
  p = good;
  for (int i = 0; i < 4; ++i) p.rotor_position_B.col(i) << 0.1 * (i - 1.5), 0.0, 0.0;
  REQUIRE(contains(message_of(p), "vehicle.allocation_matrix must have full rank 4"));
  // No drag torque at all.
  p = good;
  for (auto& m : p.rotor_map) {
    m.c.setZero();
    m.d.setZero();
  }
  REQUIRE(contains(message_of(p), "vehicle.allocation_matrix must have full rank 4"));
}

TEST_CASE("vehicle parameters in float", "[model][vehicle][float]") {
  const auto pf = gust::hummingbird_700g<float>();
  INFO(pf.validate().message());
  REQUIRE(pf.validate().ok());
  const auto pd = gust::hummingbird_700g<double>().cast<float>();
  REQUIRE(pd.validate().ok());
  REQUIRE(pf.allocation_matrix().isApprox(pd.allocation_matrix(), 1e-5f));
}

TEMPLATE_TEST_CASE("a 6S map that decreases below idle is accepted by a vehicle idling at u = 0.4",
                   "[model][vehicle][regression]", float, double) {
  // Issue 11: validate() required df/du > 0 at u = 0 for every voltage of the map, so this
  // map (df/du < 0 at u = 0 above 24.29 V) was rejected although the ESC never sees u < 0.4.
  using T = TestType;
  gust::VehicleParams<T, 4> p = six_s_quad<T>();
  INFO(p.validate().message());
  REQUIRE(p.validate().ok());
  const gust::Mixer<T, 4> mixer(p);
  REQUIRE(mixer.configured());
  // The mixer works up to the top of the map's voltage range (no clamping of voltage_max needed).
  for (const T V : {T(21.0), T(22.2), T(24.29), T(25.2)}) {
    const gust::Vec4<T> hover(p.weight(), T(0.1), T(-0.2), T(0.05));
    gust::AllocationResult<T, 4> a;
    REQUIRE(mixer.allocate(hover, V, a) == gust::Status::kOk);
    REQUIRE((a.command.array() >= T(0.4)).all());
    const T tol = std::is_same<T, float>::value ? T(1e-3) : T(1e-9);
    REQUIRE((a.wrench - hover).cwiseAbs().maxCoeff() <= tol * hover(0));
  }
  // The same map with the mixer free to go down to u = 0 is still rejected, naming the corner.
  p.command_min = T(0);
  const std::string msg(p.validate().message());
  REQUIRE(msg.find("vehicle.rotor_map[0].thrust must be strictly increasing in the command on [0, 1]") == 0);
  REQUIRE(msg.find("u = 0, V = 25.2") != std::string::npos);
}

TEST_CASE("vehicle validates its command limits before the maps, and maps on its range", "[model][vehicle]") {
  auto p = six_s_quad();
  p.command_min = 0.9;
  p.command_max = 0.4;
  REQUIRE(contains(message_of(p), "vehicle.command_min must be < vehicle.command_max"));
  p.command_min = std::numeric_limits<double>::quiet_NaN();
  REQUIRE(contains(message_of(p), "vehicle.command_min must be in [0, 1]"));
  // The torque sign is checked on the range too: negative at u = 0 above 25 V.
  p = six_s_quad();
  p.command_min = 0.0;
  for (auto& m : p.rotor_map) {  // thrust increasing everywhere, torque unchanged
    m.a(1) = 1.0;
    m.b(1) = 0.0;
  }
  REQUIRE(contains(message_of(p), "vehicle.rotor_map[0].torque must be >= 0 on the command range [0, 1]"));
  p.command_min = 0.4;
  REQUIRE(p.validate().ok());
}

TEST_CASE("vehicle without a torque model: spin-balance row, all rotors or none", "[model][vehicle]") {
  auto p = thrust_only_quad_x();
  INFO(p.validate().message());
  REQUIRE(p.validate().ok());
  REQUIRE_FALSE(p.yaw_torque_known());
  const Eigen::Matrix4d A = p.allocation_matrix();
  for (int i = 0; i < 4; ++i)
    REQUIRE(A(3, i) == gust::reaction_torque_sign(p.rotor_spin[static_cast<std::size_t>(i)]));
  REQUIRE(A.topRows<3>() == nonlinear_quad_x().allocation_matrix().topRows<3>());

  auto mixed = nonlinear_quad_x();
  mixed.rotor_map[2] = mixed.rotor_map[2].without_torque();
  REQUIRE(contains(message_of(mixed), "vehicle.rotor_map[2] torque_known must match rotor_map[0]"));

  // Without yaw torque, rotors that all spin the same way still leave no yaw balance to hold.
  p.rotor_spin.fill(gust::RotorSpin::kCw);
  REQUIRE(contains(message_of(p), "vehicle.allocation_matrix must have full rank 4"));
}
