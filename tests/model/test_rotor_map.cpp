// Tests of gust/model/rotor_map.hpp and rotor_map_io.hpp: the voltage-dependent quadratic
// maps of paper §II-B, their derivatives (against central differences), the saturating
// inverse (round trip, near-linear maps, statuses, a command range), validation on the whole
// or a partial command range, maps without a torque model, PWM helpers, serialization.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include "gust/model/rotor_map.hpp"
#include "gust/model/rotor_map_io.hpp"
#include "gust/model/vehicle.hpp"
#include "mixer_fixtures.hpp"

template struct gust::RotorMap<float>;
template struct gust::RotorMap<double>;
template struct gust::PwmRange<float>;

namespace {

// A map with every coefficient non-zero and a drag torque that is not proportional to the
// thrust, valid on 10.5–12.6 V.
template <typename Scalar = double>
gust::RotorMap<Scalar> generic_map() {
  gust::RotorMap<Scalar> m;
  m.a << Scalar(0.02), Scalar(0.4), Scalar(2.2);
  m.b << Scalar(-0.001), Scalar(0.03), Scalar(0.25);
  m.c << Scalar(0.0002), Scalar(0.004), Scalar(0.05);
  m.d << Scalar(0.00001), Scalar(0.0004), Scalar(0.002);
  m.voltage_min = Scalar(10.5);
  m.voltage_max = Scalar(12.6);
  return m;
}

std::string message_of(const gust::Validation& v) { return std::string(v.message()); }

}  // namespace

TEST_CASE("rotor map evaluates the paper's voltage-dependent quadratic", "[model][rotor_map]") {
  const auto m = generic_map();
  const double u = 0.37, V = 11.4;
  const double f = (m.a(0) + m.b(0) * V) + (m.a(1) + m.b(1) * V) * u + (m.a(2) + m.b(2) * V) * u * u;
  const double eta = (m.c(0) + m.d(0) * V) + (m.c(1) + m.d(1) * V) * u + (m.c(2) + m.d(2) * V) * u * u;
  REQUIRE(m.thrust(u, V) == Approx(f).epsilon(1e-15));
  REQUIRE(m.torque(u, V) == Approx(eta).epsilon(1e-15));
  REQUIRE(m.validate().ok());

  // Clamping to the domain: nothing is extrapolated.
  REQUIRE(m.thrust(1.3, V) == m.thrust(1.0, V));
  REQUIRE(m.thrust(-0.2, V) == m.thrust(0.0, V));
  REQUIRE(m.thrust(u, 14.0) == m.thrust(u, 12.6));
  REQUIRE(m.thrust(u, 3.0) == m.thrust(u, 10.5));
  REQUIRE(m.dthrust_dV(u, 14.0) == 0.0);
  REQUIRE(m.dthrust_du(1.3, V) == 0.0);
}

TEST_CASE("rotor map derivatives match central differences", "[model][rotor_map]") {
  const auto m = generic_map();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(0.02, 0.98), Vd(10.6, 12.5);
  const double h = 1e-6;
  for (int k = 0; k < 200; ++k) {
    const double u = U(rng), V = Vd(rng);
    const double fd_u = (m.thrust(u + h, V) - m.thrust(u - h, V)) / (2 * h);
    const double td_u = (m.torque(u + h, V) - m.torque(u - h, V)) / (2 * h);
    const double fd_V = (m.thrust(u, V + h) - m.thrust(u, V - h)) / (2 * h);
    const double td_V = (m.torque(u, V + h) - m.torque(u, V - h)) / (2 * h);
    REQUIRE(m.dthrust_du(u, V) == Approx(fd_u).epsilon(1e-7));
    REQUIRE(m.dtorque_du(u, V) == Approx(td_u).epsilon(1e-7));
    REQUIRE(m.dthrust_dV(u, V) == Approx(fd_V).epsilon(1e-6).margin(1e-9));
    REQUIRE(m.dtorque_dV(u, V) == Approx(td_V).epsilon(1e-6).margin(1e-11));

    // dη/df of the torque-for-thrust composition.
    const double f = m.thrust(u, V);
    const double hf = 1e-6 * m.max_thrust(V);
    double deta_df = 0;
    m.torque_for_thrust(f, V, &deta_df);
    const double fd = (m.torque_for_thrust(f + hf, V) - m.torque_for_thrust(f - hf, V)) / (2 * hf);
    REQUIRE(deta_df == Approx(fd).epsilon(1e-6));
    REQUIRE(m.torque_for_thrust(f, V) == Approx(m.torque(u, V)).epsilon(1e-12));
  }
}

TEST_CASE("inverse map round trip over the valid range", "[model][rotor_map]") {
  const gust::RotorMap<double> maps[] = {generic_map(), gust::hummingbird_rotor_map()};
  for (const auto& m : maps) {
    double worst = 0;
    for (int iv = 0; iv <= 8; ++iv) {
      const double V = m.voltage_min + (m.voltage_max - m.voltage_min) * iv / 8.0;
      for (int iu = 0; iu <= 1000; ++iu) {
        const double u = iu / 1000.0;
        const gust::RotorCommand<double> c = m.command_for_thrust(m.thrust(u, V), V);
        REQUIRE(c.status == gust::Status::kOk);
        worst = std::max(worst, std::abs(c.command - u));
      }
    }
    INFO("worst |inverse(forward(u)) - u| = " << worst);
    REQUIRE(worst <= 1e-12);
  }
}

TEST_CASE("inverse map is exact for near-linear maps (a2 + b2 V ~ 0)", "[model][rotor_map]") {
  // p2 = a2 + b2 V crosses zero at V = 11.5: exactly linear there, slightly convex/concave
  // around it; and a map that is linear at every voltage.
  gust::RotorMap<double> m = generic_map();
  m.b(2) = 1e-3;
  m.a(2) = -m.b(2) * 11.5;
  REQUIRE(m.validate().ok());
  gust::RotorMap<double> lin = generic_map();
  lin.a(2) = lin.b(2) = 0.0;
  REQUIRE(lin.validate().ok());
  gust::RotorMap<double> tiny = generic_map();
  tiny.a(2) = 1e-14;
  tiny.b(2) = 0.0;
  for (const auto& map : {m, lin, tiny}) {
    double worst = 0;
    for (const double V : {10.5, 11.0, 11.5, 11.5 + 1e-9, 12.0, 12.6}) {
      for (int iu = 0; iu <= 1000; ++iu) {
        const double u = iu / 1000.0;
        const auto c = map.command_for_thrust(map.thrust(u, V), V);
        REQUIRE(c.status == gust::Status::kOk);
        REQUIRE(std::isfinite(c.command));
        worst = std::max(worst, std::abs(c.command - u));
      }
    }
    INFO("worst round-trip error " << worst);
    REQUIRE(worst <= 1e-12);
  }
}

TEST_CASE("inverse map saturates with a status and never returns NaN", "[model][rotor_map]") {
  const auto m = generic_map();
  const double V = 11.1;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  auto above = m.command_for_thrust(m.max_thrust(V) + 0.5, V);
  REQUIRE(above.command == 1.0);
  REQUIRE(above.status == gust::Status::kSaturated);
  auto below = m.command_for_thrust(m.min_thrust(V) - 0.5, V);
  REQUIRE(below.command == 0.0);
  REQUIRE(below.status == gust::Status::kSaturated);
  auto at_max = m.command_for_thrust(m.max_thrust(V), V);
  REQUIRE(at_max.command == 1.0);
  REQUIRE(at_max.status == gust::Status::kOk);
  auto at_min = m.command_for_thrust(m.min_thrust(V), V);
  REQUIRE(at_min.command == 0.0);
  REQUIRE(at_min.status == gust::Status::kOk);

  for (const auto& bad : {m.command_for_thrust(nan, V), m.command_for_thrust(1.0, nan),
                          m.command_for_thrust(inf, V), m.command_for_thrust(-inf, V),
                          m.command_for_thrust(1.0, inf)}) {
    REQUIRE(bad.status == gust::Status::kNanInput);
    REQUIRE(bad.command == 0.0);
  }
  // Outside the voltage range the inverse uses the nearest valid voltage, like the forward map.
  const double f = m.thrust(0.6, 13.5);
  const auto c = m.command_for_thrust(f, 13.5);
  REQUIRE(c.status == gust::Status::kOk);
  REQUIRE(c.command == Approx(0.6).margin(1e-12));
  double deta = -1;
  m.torque_for_thrust(m.max_thrust(V) + 1, V, &deta);
  REQUIRE(deta == 0.0);
}

TEST_CASE("rotor map validation names the bad field", "[model][rotor_map]") {
  REQUIRE_FALSE(gust::RotorMap<double>{}.validate().ok());

  auto m = generic_map();
  m.a(1) = std::numeric_limits<double>::quiet_NaN();
  REQUIRE(message_of(m.validate()).find("rotor_map.a[1] must be finite") != std::string::npos);

  m = generic_map();
  m.voltage_min = 0.0;
  REQUIRE(message_of(m.validate()).find("rotor_map.voltage_min must be > 0") != std::string::npos);

  m = generic_map();
  m.voltage_max = 9.0;
  REQUIRE(message_of(m.validate()).find("rotor_map.voltage_max must be >= voltage_min") !=
          std::string::npos);

  // Decreasing near u = 0 at every voltage.
  m = generic_map();
  m.a(1) = -1.0;
  m.b(1) = 0.0;
  std::string msg = message_of(m.validate());
  REQUIRE(msg.find("rotor_map.thrust must be strictly increasing") != std::string::npos);
  REQUIRE(msg.find("u = 0") != std::string::npos);

  // Increasing at 10.5 V but not at 12.6 V near u = 1: only a corner check catches it.
  m = generic_map();
  m.a(2) = 2.0;
  m.b(2) = -0.2;
  REQUIRE(m.dthrust_du(1.0, 10.5) > 0.0);
  REQUIRE(m.dthrust_du(1.0, 12.6) < 0.0);
  msg = message_of(m.validate());
  REQUIRE(msg.find("strictly increasing") != std::string::npos);
  REQUIRE(msg.find("V = 12.6") != std::string::npos);

  m = generic_map();
  m.c << -0.1, 0.0, 0.0;
  m.d.setZero();
  REQUIRE(message_of(m.validate()).find("rotor_map.torque must be >= 0 at full command") !=
          std::string::npos);

  m = generic_map();
  REQUIRE(message_of(m.validate("rotor_map[3]")).empty());
  m.voltage_min = -1;
  REQUIRE(message_of(m.validate("rotor_map[3]")).find("rotor_map[3].voltage_min") == 0);
}

TEST_CASE("voltage-scaled map linearizes f ~ V^2 about the nominal voltage", "[model][rotor_map]") {
  const Eigen::Vector3d f_nom(0.0, 0.3, 5.7);
  const auto m = gust::voltage_scaled_rotor_map<double>(f_nom, 0.016, 11.1, 10.5, 12.6);
  REQUIRE(m.validate().ok());
  for (const double u : {0.1, 0.5, 1.0}) {
    const double nominal = f_nom(0) + f_nom(1) * u + f_nom(2) * u * u;
    REQUIRE(m.thrust(u, 11.1) == Approx(nominal).epsilon(1e-14));
    REQUIRE(m.torque(u, 11.1) == Approx(0.016 * nominal).epsilon(1e-14));
    for (const double V : {10.5, 11.8, 12.6}) {
      const double quad = nominal * (V / 11.1) * (V / 11.1);
      REQUIRE(std::abs(m.thrust(u, V) / quad - 1.0) < 0.015);
    }
  }
}

TEST_CASE("PWM helpers are exact inverses with configurable endpoints", "[model][rotor_map]") {
  REQUIRE(gust::command_from_pwm(1500.0) == 0.5);
  REQUIRE(gust::command_from_pwm(1000.0) == 0.0);
  REQUIRE(gust::pwm_from_command(1.0) == 2000.0);
  const gust::PwmRange<double> r{1100.0, 1900.0};
  REQUIRE(r.validate().ok());
  REQUIRE(gust::command_from_pwm(1100.0, r) == 0.0);
  REQUIRE(gust::command_from_pwm(1900.0, r) == 1.0);
  for (double p = 900.0; p <= 2100.0; p += 7.25)
    REQUIRE(gust::pwm_from_command(gust::command_from_pwm(p, r), r) == Approx(p).epsilon(1e-15));
  const gust::PwmRange<double> bad{2000.0, 1000.0};
  REQUIRE(bad.validate().message().find("pwm.min_us must be < pwm.max_us") != std::string::npos);
  REQUIRE(gust::command_from_pwm(1500.0f) == 0.5f);
}

TEST_CASE("rotor map in float: round trip and saturation", "[model][rotor_map][float]") {
  const gust::RotorMap<float> m = generic_map<double>().cast<float>();
  REQUIRE(m.validate().ok());
  float worst = 0;
  for (int iu = 0; iu <= 200; ++iu) {
    const float u = static_cast<float>(iu) / 200.0f;
    const auto c = m.command_for_thrust(m.thrust(u, 11.1f), 11.1f);
    REQUIRE(c.status == gust::Status::kOk);
    worst = std::max(worst, std::abs(c.command - u));
  }
  REQUIRE(worst < 2e-5f);
  REQUIRE(m.command_for_thrust(100.0f, 11.1f).status == gust::Status::kSaturated);
  REQUIRE(gust::hummingbird_rotor_map<float>().validate().ok());
}

TEST_CASE("rotor map text format round trips exactly and rejects malformed input",
          "[model][rotor_map][io]") {
  const auto m = generic_map();
  std::stringstream ss;
  gust::write_rotor_map(ss, m, {"test map"});
  const gust::RotorMap<double> back = gust::read_rotor_map(ss, "mem");
  REQUIRE(back.a == m.a);
  REQUIRE(back.b == m.b);
  REQUIRE(back.c == m.c);
  REQUIRE(back.d == m.d);
  REQUIRE(back.voltage_min == m.voltage_min);
  REQUIRE(back.voltage_max == m.voltage_max);
  REQUIRE(gust::rotor_map_cpp_initializer(m).find("map.a << ") != std::string::npos);

  auto error_of = [](const std::string& text) {
    std::istringstream in(text);
    try {
      gust::read_rotor_map(in, "bad.map");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  REQUIRE(error_of("").find("bad.map:1: not a gust rotor map") == 0);
  REQUIRE(error_of("hello,1\n").find("bad.map:1: expected 'gust_rotor_map,1'") == 0);
  REQUIRE(error_of("gust_rotor_map,2\n").find("bad.map:1: unsupported") == 0);
  REQUIRE(error_of("# c\ngust_rotor_map,1\nvoltage_range,1,2\na,1,x,3\n")
              .find("bad.map:4: field 3 is not a number: 'x'") == 0);
  REQUIRE(error_of("gust_rotor_map,1\nvoltage_range,1,2\na,1,2\n").find("bad.map:3: a needs 3") == 0);
  REQUIRE(error_of("gust_rotor_map,1\nvoltage_range,1,2\na,1,2,3\nb,1,2,3\nc,1,2,3\n")
              .find("missing record 'd'") != std::string::npos);
  REQUIRE(error_of("gust_rotor_map,1\nwhat,1\n").find("bad.map:2: unknown record 'what'") == 0);
}

TEMPLATE_TEST_CASE("a map is validated only on the command range it is used on", "[model][rotor_map]", float,
                   double) {
  using T = TestType;
  const gust::RotorMap<T> m = six_s_idle_map<T>();
  // Decreasing at u = 0 above 24.29 V: invalid on [0, 1]...
  REQUIRE(m.dthrust_du(T(0), T(25.2)) < T(0));
  REQUIRE(m.dthrust_du(T(0), T(24.0)) > T(0));
  const std::string whole = message_of(m.validate());
  INFO(whole);
  REQUIRE(whole.find("rotor_map.thrust must be strictly increasing in the command on [0, 1]") == 0);
  REQUIRE(whole.find("u = 0, V = 25.2") != std::string::npos);
  // ...and valid on the commands an ESC idling at 1400 µs receives.
  INFO(message_of(m.validate_on(T(0.4), T(1))));
  REQUIRE(m.validate_on(T(0.4), T(1)).ok());
  REQUIRE(m.validate_on(T(0.4), T(0.9)).ok());
  // Its drag torque is negative at u = 0 above 25 V, also outside [0.4, 1].
  REQUIRE(m.torque(T(0), T(25.2)) < T(0));
  REQUIRE(m.validate_torque_on(T(0.4), T(1)).ok());
  REQUIRE(message_of(m.validate_torque_on(T(0), T(1))).find("rotor_map.torque must be >= 0 on the command range") == 0);

  // The ranged inverse stays on the increasing branch; u = 0.4 ↔ 1400 µs.
  REQUIRE(gust::pwm_from_command(T(0.4)) == Approx(1400.0));
  T worst = 0;
  for (const T V : {T(21.0), T(22.2), T(24.29), T(25.2)}) {
    for (int k = 0; k <= 600; ++k) {
      const T u = T(0.4) + T(0.6) * static_cast<T>(k) / T(600);
      const gust::RotorCommand<T> c = m.command_for_thrust(m.thrust(u, V), V, T(0.4), T(1));
      REQUIRE(c.status == gust::Status::kOk);
      worst = std::max(worst, std::abs(c.command - u));
    }
    const auto below = m.command_for_thrust(m.thrust(T(0.4), V) - T(0.1), V, T(0.4), T(1));
    REQUIRE(below.status == gust::Status::kSaturated);
    REQUIRE(below.command == T(0.4));
    const auto above = m.command_for_thrust(m.thrust(T(1), V) + T(1), V, T(0.4), T(1));
    REQUIRE(above.status == gust::Status::kSaturated);
    REQUIRE(above.command == T(1));
  }
  INFO("worst round-trip error " << worst);
  REQUIRE(worst <= (std::is_same<T, float>::value ? T(2e-5) : T(1e-12)));
}

TEST_CASE("torque sign is checked on the command range, including the parabola's vertex",
          "[model][rotor_map]") {
  auto m = generic_map();
  // Negative only near idle: a bad extrapolation below u = 0.3.
  m.c << -0.01, 0.05, 0.0;
  m.d.setZero();
  std::string msg = message_of(m.validate());
  REQUIRE(msg.find("rotor_map.torque must be >= 0 on the command range [0, 1]") == 0);
  REQUIRE(msg.find("at u = 0,") != std::string::npos);
  REQUIRE(m.validate_on(0.3, 1.0).ok());
  // Negative only near full command: fine for a vehicle that never goes above 0.6.
  m.c << 0.01, 0.02, -0.05;
  REQUIRE(message_of(m.validate()).find("rotor_map.torque must be >= 0 at full command") == 0);
  REQUIRE(m.validate_on(0.0, 0.6).ok());
  // Positive at both ends, negative in between (a convex fit): only the vertex finds it.
  m.c << 0.01, -0.1, 0.1;
  REQUIRE(m.torque(0.0, 11.0) > 0.0);
  REQUIRE(m.torque(1.0, 11.0) > 0.0);
  msg = message_of(m.validate());
  REQUIRE(msg.find("rotor_map.torque must be >= 0 on the command range [0, 1]") == 0);
  REQUIRE(msg.find("at u = 0.5,") != std::string::npos);
  REQUIRE(m.validate_on(0.0, 0.1).ok());  // roots at 0.113 and 0.887
  REQUIRE(m.validate_on(0.9, 1.0).ok());
  // A torque that vanishes at idle, fitted exactly, may land a rounding error below zero:
  // that is zero. A real negative value is not.
  m.c << -1e-19, 0.004, 0.05;
  REQUIRE(m.validate().ok());
  m.c(0) = -1e-12;
  REQUIRE(message_of(m.validate()).find("rotor_map.torque must be >= 0 on the command range") == 0);
}

TEST_CASE("hostile maps and ranges: NaN/Inf coefficients, inverted and NaN ranges",
          "[model][rotor_map]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const double bad : {nan, inf, -inf}) {
    for (int field = 0; field < 4; ++field) {
      auto m = generic_map();
      gust::Vec3<double>* v[] = {&m.a, &m.b, &m.c, &m.d};
      (*v[field])(2) = bad;
      const std::string msg = message_of(m.validate());
      INFO(msg);
      REQUIRE(msg.find(std::string("rotor_map.") + "abcd"[field] + "[2] must be finite") == 0);
      REQUIRE_FALSE(m.validate_on(0.2, 0.8).ok());
    }
    auto m = generic_map();
    m.voltage_max = bad;
    REQUIRE_FALSE(m.validate().ok());
  }
  const auto m = generic_map();
  for (const auto& r : {std::make_pair(0.8, 0.2), std::make_pair(0.5, 0.5), std::make_pair(-0.1, 1.0),
                        std::make_pair(0.0, 1.5), std::make_pair(nan, 1.0), std::make_pair(0.0, nan),
                        std::make_pair(-inf, inf)}) {
    const std::string msg = message_of(m.validate_on(r.first, r.second));
    INFO("range [" << r.first << ", " << r.second << "]: " << msg);
    REQUIRE(msg.find("rotor_map.command_range must satisfy 0 <= min < max <= 1") == 0);
  }
  for (const auto& r : {std::make_pair(0.8, 0.2), std::make_pair(-0.1, 1.0), std::make_pair(0.0, 1.5),
                        std::make_pair(nan, 1.0), std::make_pair(0.0, nan)}) {
    const auto c = m.command_for_thrust(1.0, 11.1, r.first, r.second);
    REQUIRE(c.status == gust::Status::kInvalidArgument);
    REQUIRE(std::isfinite(c.command));
    REQUIRE(c.command >= 0.0);
    REQUIRE(c.command <= 1.0);
  }
  const auto c = m.command_for_thrust(nan, 11.1, 0.2, 0.8);
  REQUIRE(c.status == gust::Status::kNanInput);
  REQUIRE(c.command == 0.2);
}

TEMPLATE_TEST_CASE("a map without a torque model says so instead of holding zeros", "[model][rotor_map]",
                   float, double) {
  using T = TestType;
  gust::RotorMap<T> m = generic_map<T>().without_torque();
  REQUIRE_FALSE(m.torque_known);
  REQUIRE(m.validate().ok());
  REQUIRE(std::isnan(m.torque(T(0.5), T(11))));
  REQUIRE(std::isnan(m.dtorque_du(T(0.5), T(11))));
  REQUIRE(std::isnan(m.dtorque_dV(T(0.5), T(11))));
  REQUIRE(m.torque_coefficients(T(11)).array().isNaN().all());
  T deta = 0;
  REQUIRE(std::isnan(m.torque_for_thrust(m.thrust(T(0.5), T(11)), T(11), &deta)));
  REQUIRE(std::isnan(deta));
  // The thrust side is untouched.
  REQUIRE(m.thrust(T(0.5), T(11)) == generic_map<T>().thrust(T(0.5), T(11)));
  REQUIRE(m.command_for_thrust(m.thrust(T(0.5), T(11)), T(11)).status == gust::Status::kOk);
  // Torque coefficients are ignored, whatever they hold.
  m.c << T(-1), std::numeric_limits<T>::quiet_NaN(), T(0);
  REQUIRE(m.validate().ok());
  REQUIRE(m.validate_torque_on(T(0), T(1)).ok());
  // A cast keeps the flag.
  REQUIRE_FALSE(m.template cast<double>().torque_known);
  REQUIRE(generic_map<T>().template cast<float>().torque_known);
}

TEST_CASE("rotor map file without a torque model round trips and rejects contradictions",
          "[model][rotor_map][io]") {
  const auto m = generic_map().without_torque();
  std::stringstream ss;
  gust::write_rotor_map(ss, m);
  const std::string text = ss.str();
  REQUIRE(text.find("torque,unknown\n") != std::string::npos);
  REQUIRE(text.find("\nc,") == std::string::npos);
  REQUIRE(text.find("\nd,") == std::string::npos);
  const auto back = gust::read_rotor_map(ss, "mem");
  REQUIRE_FALSE(back.torque_known);
  REQUIRE(back.a == m.a);
  REQUIRE(back.b == m.b);
  REQUIRE(back.voltage_min == m.voltage_min);
  REQUIRE(back.voltage_max == m.voltage_max);
  REQUIRE(back.validate().ok());
  const std::string cpp = gust::rotor_map_cpp_initializer(m);
  REQUIRE(cpp.find("map.torque_known = false;") != std::string::npos);
  REQUIRE(cpp.find("map.c") == std::string::npos);
  // A map with a torque model still writes c and d and no torque record.
  std::stringstream with;
  gust::write_rotor_map(with, generic_map());
  REQUIRE(with.str().find("torque,") == std::string::npos);
  REQUIRE(gust::read_rotor_map(with, "mem").torque_known);

  auto error_of = [](const std::string& body) {
    std::istringstream in("gust_rotor_map,1\nvoltage_range,10,12\na,0,1,1\nb,0,0,0\n" + body);
    try {
      gust::read_rotor_map(in, "bad.map");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  REQUIRE(error_of("torque,unknown\nc,0,0,0\n").find("contradicts the torque record 'c'") != std::string::npos);
  REQUIRE(error_of("torque,maybe\n").find("bad.map:5: expected 'torque,unknown'") == 0);
  REQUIRE(error_of("torque\n").find("bad.map:5: expected 'torque,unknown'") == 0);
  REQUIRE(error_of("").find("missing record 'c'") != std::string::npos);
  REQUIRE(error_of("torque,unknown\n").empty());
}
