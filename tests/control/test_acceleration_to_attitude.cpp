// Tests of gust/control/acceleration_to_attitude.hpp: the round trip R(q) e_z T/m + g = a_des
// when no limit is active, the ZYX yaw of the output, tilt and thrust limits under random
// (including absurd) inputs, vertical priority when tilt-limited, free fall, the degenerate
// heading branch, NaN input, config validation; float and double.
#include <catch2/catch.hpp>

#include "helpers/config_check.hpp"

#include <cmath>
#include <limits>

#include "gust/control/acceleration_to_attitude.hpp"
#include "gust/geometry/euler.hpp"
#include "gust/geometry/so3.hpp"
#include "helpers/random.hpp"

template class gust::AccelerationToAttitude<float>;
template class gust::AccelerationToAttitude<double>;

namespace {
template <typename T>
double tol();
template <>
double tol<double>() {
  return 1e-9;
}
template <>
double tol<float>() {
  return 2e-4;
}

template <typename T>
gust::Vec3<T> v3(const Eigen::Vector3d& v) {
  return v.cast<T>();
}

// Tilt of the body z-axis from vertical [rad].
template <typename T>
double tilt_of(const gust::Quat<T>& q) {
  const Eigen::Vector3d z = (q.template cast<double>() * Eigen::Vector3d::UnitZ());
  return std::acos(std::min(1.0, std::max(-1.0, z.z())));
}
}  // namespace

TEMPLATE_TEST_CASE("acceleration -> attitude round trip when unsaturated", "[control][setpoint]", float,
                   double) {
  using T = TestType;
  const gust::AccelerationToAttitude<T> conv;
  const auto& c = conv.config();
  gust_test::Rng rng(7);
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d a = rng.vec<3>(-6, 6);
    const double yaw = rng.uniform(-M_PI, M_PI);
    const Eigen::Vector3d f = a + Eigen::Vector3d(0, 0, gust::kGravity);
    // Only inputs strictly inside every limit.
    const double tilt = std::atan2(f.head<2>().norm(), f.z());
    const double T_req = static_cast<double>(c.mass) * f.norm();
    if (f.z() <= 0 || tilt > 0.98 * static_cast<double>(c.max_tilt) ||
        T_req > 0.98 * static_cast<double>(c.max_thrust) || T_req < 1.02 * static_cast<double>(c.min_thrust))
      continue;
    ++checked;
    gust::AttitudeThrustSetpoint<T> sp;
    gust::Vec3<T> a_ach;
    REQUIRE(conv.compute(v3<T>(a), T(yaw), &sp, &a_ach) == gust::Status::kOk);
    const Eigen::Vector3d back = gust::acceleration_from_setpoint(sp, c.mass).template cast<double>();
    CHECK((back - a).norm() < tol<T>() * 100);
    CHECK((a_ach.template cast<double>() - a).norm() < tol<T>() * 100);
    CHECK(std::abs(static_cast<double>(sp.q_W_B.norm()) - 1.0) < tol<T>());
    // Yaw respected: ZYX yaw of the output, and the body x-axis heading.
    const Eigen::Vector3d e = gust::euler_from_quaternion(sp.q_W_B.template cast<double>());
    CHECK(std::abs(gust::wrap_pi(e(2) - yaw)) < tol<T>() * 100);
    const Eigen::Vector3d x_B = sp.q_W_B.template cast<double>() * Eigen::Vector3d::UnitX();
    CHECK(std::abs(gust::wrap_pi(std::atan2(x_B.y(), x_B.x()) - yaw)) < tol<T>() * 100);
  }
  CHECK(checked > 500);
}

TEMPLATE_TEST_CASE("tilt and thrust limits are never exceeded", "[control][setpoint]", float, double) {
  using T = TestType;
  typename gust::AccelerationToAttitude<T>::Config cfg;
  cfg.max_tilt = T(25.0 * M_PI / 180.0);
  cfg.min_thrust = T(1.0);
  cfg.max_thrust = T(12.0);
  const gust::AccelerationToAttitude<T> conv(cfg);
  gust_test::Rng rng(11);
  int saturated = 0;
  for (int i = 0; i < 5000; ++i) {
    // Mix of scales: ordinary, huge, near free fall, exactly free fall.
    Eigen::Vector3d a;
    switch (i % 4) {
      case 0: a = rng.vec<3>(-20, 20); break;
      case 1: a = rng.vec<3>(-1e6, 1e6); break;
      case 2: a = Eigen::Vector3d(0, 0, -gust::kGravity) + rng.vec<3>(-1e-3, 1e-3); break;
      default: a = Eigen::Vector3d(rng.uniform(-5, 5), rng.uniform(-5, 5), -gust::kGravity); break;
    }
    const double yaw = rng.uniform(-10, 10);
    gust::AttitudeThrustSetpoint<T> sp;
    gust::Vec3<T> a_ach;
    const gust::Status s = conv.compute(v3<T>(a), T(yaw), &sp, &a_ach);
    REQUIRE(gust::is_ok(s));
    if (s == gust::Status::kSaturated) ++saturated;
    REQUIRE(gust::all_finite(sp.q_W_B.coeffs()));
    REQUIRE(std::isfinite(static_cast<double>(sp.thrust)));
    CHECK(tilt_of(sp.q_W_B) <= static_cast<double>(cfg.max_tilt) + 1e3 * tol<T>());
    CHECK(sp.thrust >= cfg.min_thrust);
    CHECK(sp.thrust <= cfg.max_thrust);
    CHECK(std::abs(static_cast<double>(sp.q_W_B.norm()) - 1.0) < tol<T>());
    // The reported achieved acceleration is what the setpoint really does.
    const Eigen::Vector3d back = gust::acceleration_from_setpoint(sp, cfg.mass).template cast<double>();
    CHECK((back - a_ach.template cast<double>()).norm() < tol<T>() * 1e3);
  }
  CHECK(saturated > 2500);
}

TEMPLATE_TEST_CASE("tilt limit keeps the vertical acceleration first", "[control][setpoint]", float, double) {
  using T = TestType;
  const gust::AccelerationToAttitude<T> conv;
  const double max_tilt = static_cast<double>(conv.config().max_tilt);
  // 8 m/s² sideways at hover needs ≈ 39° > 35°: horizontal is cut, vertical kept.
  const Eigen::Vector3d a(8.0 * std::cos(0.3), 8.0 * std::sin(0.3), 0.5);
  gust::AttitudeThrustSetpoint<T> sp;
  gust::Vec3<T> a_ach_T;
  REQUIRE(conv.compute(v3<T>(a), T(0.7), &sp, &a_ach_T) == gust::Status::kSaturated);
  const Eigen::Vector3d a_ach = a_ach_T.template cast<double>();
  CHECK(std::abs(a_ach.z() - a.z()) < tol<T>() * 100);
  CHECK(std::abs(tilt_of(sp.q_W_B) - max_tilt) < tol<T>() * 100);
  // Direction of the horizontal part kept.
  CHECK(std::abs(std::atan2(a_ach.y(), a_ach.x()) - 0.3) < tol<T>() * 100);
  CHECK(a_ach.head<2>().norm() < a.head<2>().norm());
  CHECK(std::abs(a_ach.head<2>().norm() - (a.z() + gust::kGravity) * std::tan(max_tilt)) < tol<T>() * 100);

  // Thrust limit bites too: vertical still kept, horizontal cut further.
  const Eigen::Vector3d a2(8.0, 0.0, 9.0);  // f_z = 18.81: T_z = 13.2 N of 14 N leaves 6.8 m/s² sideways
  REQUIRE(conv.compute(v3<T>(a2), T(0), &sp, &a_ach_T) == gust::Status::kSaturated);
  CHECK(std::abs(static_cast<double>(sp.thrust - conv.config().max_thrust)) < tol<T>() * 100);
  CHECK(std::abs(static_cast<double>(a_ach_T.z()) - a2.z()) < tol<T>() * 100);
  // Even more than T_max vertically: level, full thrust.
  REQUIRE(conv.compute(v3<T>(Eigen::Vector3d(3, 0, 30)), T(0), &sp, &a_ach_T) == gust::Status::kSaturated);
  CHECK(tilt_of(sp.q_W_B) < tol<T>() * 100);
  CHECK(sp.thrust == conv.config().max_thrust);
}

TEMPLATE_TEST_CASE("free fall and downward demands give a level, minimum-thrust setpoint", "[control][setpoint]",
                   float, double) {
  using T = TestType;
  const gust::AccelerationToAttitude<T> conv;
  for (const Eigen::Vector3d& a : {Eigen::Vector3d(0, 0, -gust::kGravity), Eigen::Vector3d(2, -1, -15),
                                   Eigen::Vector3d(1e-9, 0, -gust::kGravity)}) {
    gust::AttitudeThrustSetpoint<T> sp;
    REQUIRE(conv.compute(v3<T>(a), T(1.0), &sp) == gust::Status::kSaturated);
    CHECK(sp.thrust == conv.config().min_thrust);
    CHECK(tilt_of(sp.q_W_B) < tol<T>() * 100);
    CHECK(std::abs(static_cast<double>(gust::euler_from_quaternion(sp.q_W_B)(2)) - 1.0) < tol<T>() * 100);
  }
}

TEMPLATE_TEST_CASE("heading construction is robust when the yaw axis meets the thrust axis", "[control][setpoint]",
                   float, double) {
  using T = TestType;
  gust_test::Rng rng(5);
  for (int i = 0; i < 500; ++i) {
    const double yaw = rng.uniform(-M_PI, M_PI);
    // z_B horizontal along y_C (the singular case of x_B = y_C × z_B), or very close to it.
    const Eigen::Vector3d y_C(-std::sin(yaw), std::cos(yaw), 0);
    Eigen::Vector3d z = (i % 2 == 0) ? y_C : (y_C + rng.vec<3>(-1e-7, 1e-7)).normalized();
    if (i % 3 == 0) z = -z;
    const gust::Quat<T> q = gust::attitude_from_thrust_direction(v3<T>(z), T(yaw));
    REQUIRE(gust::all_finite(q.coeffs()));
    const Eigen::Matrix3d R = q.template cast<double>().toRotationMatrix();
    CHECK((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < tol<T>() * 100);
    CHECK(R.determinant() > 0.99);
    CHECK((R.col(2) - z).norm() < tol<T>() * 1e3);
  }
  // Ordinary thrust directions: z column exact, yaw exact.
  for (int i = 0; i < 500; ++i) {
    Eigen::Vector3d z = rng.unit_vector();
    if (z.z() < 0.2) z.z() = 0.2 + std::abs(z.z());
    z.normalize();
    const double yaw = rng.uniform(-M_PI, M_PI);
    const gust::Quat<T> q = gust::attitude_from_thrust_direction(v3<T>(z), T(yaw));
    const Eigen::Matrix3d R = q.template cast<double>().toRotationMatrix();
    CHECK((R.col(2) - z).norm() < tol<T>() * 100);
    CHECK(std::abs(gust::wrap_pi(std::atan2(R(1, 0), R(0, 0)) - yaw)) < tol<T>() * 1e3);
  }
}

TEMPLATE_TEST_CASE("non-finite input gives kNanInput and a level hover", "[control][setpoint]", float, double) {
  using T = TestType;
  const gust::AccelerationToAttitude<T> conv;
  const T nan = std::numeric_limits<T>::quiet_NaN();
  const T inf = std::numeric_limits<T>::infinity();
  gust::AttitudeThrustSetpoint<T> sp;
  REQUIRE(conv.compute(gust::Vec3<T>(nan, 0, 0), T(0.5), &sp) == gust::Status::kNanInput);
  CHECK(sp.thrust == conv.hover_thrust());
  CHECK(tilt_of(sp.q_W_B) < tol<T>());
  CHECK(std::abs(static_cast<double>(gust::euler_from_quaternion(sp.q_W_B)(2)) - 0.5) < tol<T>() * 10);
  REQUIRE(conv.compute(gust::Vec3<T>(0, inf, 0), nan, &sp) == gust::Status::kNanInput);
  CHECK(gust::all_finite(sp.q_W_B.coeffs()));
  CHECK(sp.thrust == conv.hover_thrust());
}

TEST_CASE("setpoint config validation names the bad field", "[control][setpoint]") {
  gust::AccelerationToAttitude<double>::Config c;
  CHECK(c.validate().ok());
  c.max_tilt = 1.6;
  CHECK(c.validate().message().find("setpoint.max_tilt") != std::string::npos);
  c = {};
  c.max_thrust = 5.0;  // below hover for 0.7 kg
  CHECK(c.validate().message().find("setpoint.max_thrust") != std::string::npos);
  c = {};
  c.mass = -1;
  CHECK(c.validate().message().find("setpoint.mass") != std::string::npos);
  const gust::AccelerationToAttitude<double> a2a(c);
  gust_test::check_unconfigured(a2a, "setpoint.mass");
  gust::AttitudeThrustSetpoint<double> sp;
  CHECK(a2a.compute(Eigen::Vector3d::Zero(), 0.0, &sp) == gust::Status::kInvalidConfig);
  CHECK(sp.thrust == 0.0);
  CHECK(sp.q_W_B.coeffs().allFinite());
}
