// Tests of gust/model/autopilot_frames.hpp: each preset against a table transcribed here from
// that autopilot's own description (PX4: the control-allocation parameters of its airframe
// files, FRD positions and the moment-coefficient sign; ArduPilot: the motor-order diagrams
// of "Connect ESCs and Motors"), and the mixer's answer to a pure roll, pitch and yaw torque,
// motor by motor, in float and double.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "gust/model/autopilot_frames.hpp"
#include "gust/model/mixer.hpp"
#include "gust/model/vehicle.hpp"

template gust::VehicleParams<float, 4> gust::px4_quad_x<float>(float, float, const gust::Mat3<float>&,
                                                               const gust::RotorMap<float>&, float);
template gust::VehicleParams<double, 6> gust::ardupilot_hexa_x<double>(double, double, const gust::Mat3<double>&,
                                                                       const gust::RotorMap<double>&, double);

namespace {

// PX4, ROMFS/px4fmu_common/init.d/airframes/4001_quad_x and 6001_hexa_x: CA_ROTORn_PX, _PY
// (FRD, y to the right) and the sign of CA_ROTORn_KM (default +0.05; "positive for a rotor
// with CCW rotation").
struct Px4Rotor {
  double px, py;
  int km_sign;
};
const std::vector<Px4Rotor> kPx4QuadX = {{0.15, 0.15, +1}, {-0.15, -0.15, +1}, {0.15, -0.15, -1}, {-0.15, 0.15, -1}};
const std::vector<Px4Rotor> kPx4HexaX = {{0.0, 0.5, -1},    {0.0, -0.5, +1},   {0.43, -0.25, -1},
                                         {-0.43, 0.25, +1}, {0.43, 0.25, +1}, {-0.43, -0.25, -1}};

// ArduPilot, the motor-order diagrams (top view, nose up; green CW, blue CCW), motor 1 first.
struct Diagram {
  const char* where;  // "front-right", "rear-left", ... or "left" / "right" (mid arm)
  gust::RotorSpin spin;
};
const std::vector<Diagram> kArduQuadX = {{"front-right", gust::RotorSpin::kCcw},
                                         {"rear-left", gust::RotorSpin::kCcw},
                                         {"front-left", gust::RotorSpin::kCw},
                                         {"rear-right", gust::RotorSpin::kCw}};
const std::vector<Diagram> kArduHexaX = {{"right", gust::RotorSpin::kCw},       {"left", gust::RotorSpin::kCcw},
                                         {"front-left", gust::RotorSpin::kCw},  {"rear-right", gust::RotorSpin::kCcw},
                                         {"front-right", gust::RotorSpin::kCcw}, {"rear-left", gust::RotorSpin::kCw}};

bool has(const std::string& s, const char* what) { return s.find(what) != std::string::npos; }

template <typename Scalar, int N>
void check_px4(const gust::VehicleParams<Scalar, N>& p, const std::vector<Px4Rotor>& table) {
  REQUIRE(table.size() == static_cast<std::size_t>(N));
  for (int i = 0; i < N; ++i) {
    const Px4Rotor& r = table[static_cast<std::size_t>(i)];
    INFO("PX4 motor " << i + 1);
    // FRD → FLU: y flips. Directions only: PX4's example arms are not ours.
    const Eigen::Vector2d dir = Eigen::Vector2d(r.px, -r.py).normalized();
    const Eigen::Vector2d ours = p.rotor_position_B.col(i).template head<2>().template cast<double>().normalized();
    REQUIRE((dir - ours).norm() < 1e-2);  // PX4 writes 0.43 for 0.5·cos 30°
    REQUIRE(p.rotor_spin[static_cast<std::size_t>(i)] == (r.km_sign > 0 ? gust::RotorSpin::kCcw : gust::RotorSpin::kCw));
  }
}

template <typename Scalar, int N>
void check_diagram(const gust::VehicleParams<Scalar, N>& p, const std::vector<Diagram>& table) {
  REQUIRE(table.size() == static_cast<std::size_t>(N));
  for (int i = 0; i < N; ++i) {
    const std::string where = table[static_cast<std::size_t>(i)].where;
    INFO("ArduPilot motor " << i + 1 << " (" << where << ")");
    const Scalar x = p.rotor_position_B(0, i), y = p.rotor_position_B(1, i);
    if (has(where, "front")) REQUIRE(x > Scalar(0));
    else if (has(where, "rear")) REQUIRE(x < Scalar(0));
    else REQUIRE(x == Scalar(0));
    if (has(where, "left")) REQUIRE(y > Scalar(0));
    if (has(where, "right")) REQUIRE(y < Scalar(0));
    REQUIRE(p.rotor_spin[static_cast<std::size_t>(i)] == table[static_cast<std::size_t>(i)].spin);
  }
}

// Change of each rotor's thrust when a pure torque is added to a hover allocation, against the
// signs the layout implies (FLU: +η_x lifts the left side, +η_y lowers the nose, +η_z yaws
// counter-clockwise seen from above, which the clockwise rotors' drag reaction provides).
template <typename Scalar, int N>
void check_pure_torques(const gust::VehicleParams<Scalar, N>& p) {
  const gust::Mixer<Scalar, N> mixer(p);
  INFO(mixer.validation().message());
  REQUIRE(mixer.configured());
  const Scalar V = p.voltage_nominal;
  gust::AllocationResult<Scalar, N> hover, moved;
  REQUIRE(mixer.allocate(gust::Vec4<Scalar>(p.weight(), 0, 0, 0), V, hover) == gust::Status::kOk);
  const Scalar tiny = std::is_same<Scalar, float>::value ? Scalar(1e-4) : Scalar(1e-9);
  for (int axis = 1; axis <= 3; ++axis) {
    gust::Vec4<Scalar> w(p.weight(), 0, 0, 0);
    w(axis) = axis == 3 ? Scalar(0.02) : Scalar(0.2);
    REQUIRE(mixer.allocate(w, V, moved) == gust::Status::kOk);
    for (int i = 0; i < N; ++i) {
      const Scalar df = moved.thrust_N(i) - hover.thrust_N(i);
      const Scalar x = p.rotor_position_B(0, i), y = p.rotor_position_B(1, i);
      int expected = 0;
      if (axis == 1) expected = y > 0 ? 1 : -1;
      if (axis == 2) expected = x < 0 ? 1 : (x > 0 ? -1 : 0);
      if (axis == 3) expected = p.rotor_spin[static_cast<std::size_t>(i)] == gust::RotorSpin::kCw ? 1 : -1;
      INFO("torque axis " << axis << ", rotor " << i << " (motor " << i + 1 << "): df = " << df);
      if (expected == 0) REQUIRE(std::abs(df) <= tiny * p.weight());
      else REQUIRE(df * Scalar(expected) > tiny * p.weight());
    }
  }
}

template <typename Scalar>
gust::Mat3<Scalar> inertia() {
  return gust::Vec3<Scalar>(Scalar(0.02), Scalar(0.02), Scalar(0.04)).asDiagonal();
}

}  // namespace

TEMPLATE_TEST_CASE("PX4 and ArduPilot quad-X presets number and spin the motors as the autopilots do",
                   "[model][vehicle][autopilot]", float, double) {
  using T = TestType;
  const auto map = gust::hummingbird_rotor_map<T>();
  const auto px4 = gust::px4_quad_x<T>(T(1.5), T(0.25), inertia<T>(), map, T(11.1));
  const auto ardu = gust::ardupilot_quad_x<T>(T(1.5), T(0.25), inertia<T>(), map, T(11.1));
  INFO(px4.validate().message());
  REQUIRE(px4.validate().ok());
  REQUIRE(ardu.validate().ok());
  check_px4(px4, kPx4QuadX);
  check_diagram(ardu, kArduQuadX);
  // The two autopilots agree on this frame: each preset passes the other's table too.
  check_px4(ardu, kPx4QuadX);
  check_diagram(px4, kArduQuadX);
  for (int i = 0; i < 4; ++i) REQUIRE(px4.rotor_position_B.col(i).norm() == Approx(0.25).epsilon(1e-6));
  check_pure_torques(px4);
  check_pure_torques(ardu);
}

TEMPLATE_TEST_CASE("PX4 and ArduPilot hexa-X presets number and spin the motors as the autopilots do",
                   "[model][vehicle][autopilot]", float, double) {
  using T = TestType;
  const auto map = gust::hummingbird_rotor_map<T>();
  const auto px4 = gust::px4_hexa_x<T>(T(2.5), T(0.3), inertia<T>(), map, T(11.1));
  const auto ardu = gust::ardupilot_hexa_x<T>(T(2.5), T(0.3), inertia<T>(), map, T(11.1));
  INFO(px4.validate().message());
  REQUIRE(px4.validate().ok());
  REQUIRE(ardu.validate().ok());
  check_px4(px4, kPx4HexaX);
  check_diagram(ardu, kArduHexaX);
  check_px4(ardu, kPx4HexaX);
  check_diagram(px4, kArduHexaX);
  int spin_sum = 0;
  for (auto s : px4.rotor_spin) spin_sum += gust::reaction_torque_sign(s);
  REQUIRE(spin_sum == 0);
  check_pure_torques(px4);
  check_pure_torques(ardu);
}

TEST_CASE("gust's own quad_x is numbered differently from both autopilots", "[model][vehicle][autopilot]") {
  // The trap of issue 11: quad_x's rotor 0 is front-left, the autopilots' motor 1 front-right.
  const auto ours = gust::quad_x(1.5, 0.25, inertia<double>(), gust::hummingbird_rotor_map(), 11.1);
  const auto px4 = gust::px4_quad_x(1.5, 0.25, inertia<double>(), gust::hummingbird_rotor_map(), 11.1);
  REQUIRE(ours.rotor_position_B(1, 0) > 0.0);
  REQUIRE(px4.rotor_position_B(1, 0) < 0.0);
  // Same physical layout and spins, another order: rotor k of px4_quad_x is rotor perm[k] of quad_x.
  const int perm[4] = {3, 1, 0, 2};
  for (int k = 0; k < 4; ++k) {
    REQUIRE(px4.rotor_position_B.col(k).isApprox(ours.rotor_position_B.col(perm[k]), 1e-12));
    REQUIRE(px4.rotor_spin[static_cast<std::size_t>(k)] == ours.rotor_spin[static_cast<std::size_t>(perm[k])]);
  }
}
