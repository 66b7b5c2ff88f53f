// Property tests of gust/geometry over ≥ 1000 random samples per property, including samples
// within 1e-6 rad of gimbal lock and within 1e-6 rad of a half turn, for float and double;
// every Jacobian is checked against central differences (computed in double) at identity,
// near identity (1e-8) and at random points.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "gust/geometry.hpp"
#include "gust/numerics/numerical_jacobian.hpp"
#include "helpers/random.hpp"

using gust_test::rel_error;
using gust_test::Rng;

namespace {
constexpr int kSamples = 1000;

template <typename T>
double tol();
template <>
double tol<double>() {
  return 1e-10;
}
template <>
double tol<float>() {
  return 2e-5;
}
// Looser bound for quantities that are ill-conditioned by construction (angles recovered
// near gimbal lock, MRPs near 180°).
template <typename T>
double loose_tol() {
  return std::is_same<T, double>::value ? 1e-7 : 2e-3;
}

double rotation_angle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return gust::rotation_distance(a, b);
}

template <typename T>
Eigen::Quaterniond to_d(const Eigen::Quaternion<T>& q) {
  return q.template cast<double>();
}

// Euler samples: uniform, near gimbal lock, and small angles.
std::vector<Eigen::Vector3d> euler_samples(Rng& rng) {
  std::vector<Eigen::Vector3d> s;
  for (int i = 0; i < kSamples; ++i)
    s.emplace_back(rng.uniform(-M_PI, M_PI), rng.uniform(-M_PI / 2, M_PI / 2), rng.uniform(-M_PI, M_PI));
  for (int i = 0; i < kSamples / 4; ++i) s.push_back(rng.near_gimbal_lock(1e-6));
  for (int i = 0; i < kSamples / 4; ++i) s.push_back(rng.vec<3>(-1e-7, 1e-7));
  s.emplace_back(0, M_PI / 2, 0);
  s.emplace_back(0.3, -M_PI / 2, -1.0);
  return s;
}

// Quaternion samples: uniform, near half turn, near identity, both signs.
std::vector<Eigen::Quaterniond> quaternion_samples(Rng& rng) {
  std::vector<Eigen::Quaterniond> s;
  for (int i = 0; i < kSamples; ++i) s.push_back(rng.quaternion());
  for (int i = 0; i < kSamples / 4; ++i) s.push_back(rng.near_half_turn(1e-6));
  for (int i = 0; i < kSamples / 4; ++i)
    s.push_back(gust::quaternion_exp(Eigen::Vector3d(rng.vec<3>(-1e-8, 1e-8))));
  s.push_back(Eigen::Quaterniond::Identity());
  s.push_back(Eigen::Quaterniond(-1, 0, 0, 0));
  s.push_back(Eigen::Quaterniond(0, 1, 0, 0));
  return s;
}
}  // namespace

TEMPLATE_TEST_CASE("skew, vee and wrap_pi", "[geometry]", float, double) {
  using T = TestType;
  Rng rng(1);
  for (int i = 0; i < kSamples; ++i) {
    const gust::Vec3<T> a = rng.vec<3>(-5, 5).cast<T>(), b = rng.vec<3>(-5, 5).cast<T>();
    REQUIRE(rel_error(gust::skew(a) * b, a.cross(b)) < 10 * tol<T>());
    REQUIRE(rel_error(gust::vee(gust::skew(a)), a) < tol<T>());
    const T angle = static_cast<T>(rng.uniform(-50, 50));
    const T w = gust::wrap_pi(angle);
    REQUIRE(w > -T(EIGEN_PI));
    REQUIRE(w <= T(EIGEN_PI));
    REQUIRE(std::abs(std::sin(w) - std::sin(angle)) < 1e3 * tol<T>());
    REQUIRE(std::abs(std::cos(w) - std::cos(angle)) < 1e3 * tol<T>());
  }
  REQUIRE(gust::wrap_pi(T(EIGEN_PI)) == T(EIGEN_PI));
  REQUIRE(gust::wrap_pi(-T(EIGEN_PI)) == Approx(T(EIGEN_PI)));
  REQUIRE(gust::wrap_pi(T(0)) == T(0));
}

TEMPLATE_TEST_CASE("Euler <-> rotation matrix <-> quaternion round trips", "[geometry]", float, double) {
  using T = TestType;
  Rng rng(2);
  for (const auto& e_d : euler_samples(rng)) {
    const gust::Vec3<T> e = e_d.cast<T>();
    const gust::Mat3<T> R = gust::rotation_from_euler(e);
    // R is a proper rotation and equals the Eigen composition Rz Ry Rx.
    REQUIRE(rel_error(R.transpose() * R, gust::Mat3<T>::Identity()) < 10 * tol<T>());
    const gust::Mat3<T> R_ref = (Eigen::AngleAxis<T>(e(2), gust::Vec3<T>::UnitZ()) *
                                 Eigen::AngleAxis<T>(e(1), gust::Vec3<T>::UnitY()) *
                                 Eigen::AngleAxis<T>(e(0), gust::Vec3<T>::UnitX()))
                                    .toRotationMatrix();
    REQUIRE(rel_error(R, R_ref) < 10 * tol<T>());
    // Quaternion and matrix agree.
    const gust::Quat<T> q = gust::quaternion_from_euler(e);
    REQUIRE(std::abs(q.norm() - T(1)) < tol<T>());
    REQUIRE(rel_error(q.toRotationMatrix(), R) < 10 * tol<T>());
    // R -> e -> R reproduces the rotation everywhere, including at gimbal lock.
    const gust::Vec3<T> e2 = gust::euler_from_rotation(R);
    REQUIRE(rel_error(gust::rotation_from_euler(e2), R) < loose_tol<T>());
    REQUIRE(std::abs(e2(1)) <= T(EIGEN_PI / 2) + tol<T>());
    // Away from gimbal lock the angles themselves are recovered (wrapped).
    if (std::abs(e_d(1)) < M_PI / 2 - 1e-3) {
      for (int k = 0; k < 3; ++k)
        REQUIRE(std::abs(gust::wrap_pi(T(e2(k) - e(k)))) < 100 * tol<T>());
    }
    // q -> e -> q is the same rotation.
    const gust::Quat<T> q2 = gust::quaternion_from_euler(gust::euler_from_quaternion(q));
    REQUIRE(rotation_angle(to_d(q), to_d(q2)) < loose_tol<T>());
  }
}

TEMPLATE_TEST_CASE("Euler-rate matrices are inverse to each other", "[geometry]", float, double) {
  using T = TestType;
  Rng rng(3);
  for (int i = 0; i < kSamples; ++i) {
    const gust::Vec3<T> e = gust::Vec3<double>(rng.uniform(-M_PI, M_PI), rng.uniform(-1.4, 1.4),
                                               rng.uniform(-M_PI, M_PI)).cast<T>();
    const gust::Mat3<T> W = gust::euler_rates_from_body_rates_matrix(e);
    const gust::Mat3<T> E = gust::body_rates_from_euler_rates_matrix(e);
    REQUIRE(rel_error(W * E, gust::Mat3<T>::Identity()) < 100 * tol<T>());
  }
  // Euler rates integrate to the same attitude as body rates (small step, double only).
  if (std::is_same<T, double>::value) {
    for (int i = 0; i < 100; ++i) {
      const Eigen::Vector3d e(rng.uniform(-3, 3), rng.uniform(-1.3, 1.3), rng.uniform(-3, 3));
      const Eigen::Vector3d w = rng.vec<3>(-2, 2);
      const double dt = 1e-6;
      const Eigen::Quaterniond q1 = gust::integrate_body_rate(gust::quaternion_from_euler(e), w, dt);
      const Eigen::Vector3d e1 = e + dt * gust::euler_rates_from_body_rates_matrix(e) * w;
      REQUIRE(rotation_angle(q1, gust::quaternion_from_euler(e1)) < 1e-10);
    }
  }
}

TEMPLATE_TEST_CASE("exp/log round trips", "[geometry]", float, double) {
  using T = TestType;
  Rng rng(4);
  for (const auto& q_d : quaternion_samples(rng)) {
    const gust::Quat<T> q = q_d.cast<T>();
    const gust::Vec3<T> v = gust::quaternion_log(q);
    REQUIRE(v.norm() <= T(EIGEN_PI) + tol<T>());
    REQUIRE(rotation_angle(to_d(gust::quaternion_exp(v)), q_d) < loose_tol<T>());
  }
  for (int i = 0; i < kSamples; ++i) {
    const double angle = i < 100 ? rng.uniform(0, 1e-8) : rng.uniform(0, M_PI - 1e-3);
    const gust::Vec3<T> v = (angle * rng.unit_vector()).cast<T>();
    REQUIRE(rel_error(gust::quaternion_log(gust::quaternion_exp(v)), v) < 10 * tol<T>());
  }
}

// quaternion_exp's series branch (|θ| < 0.1) against the closed form computed in long double,
// on both sides of the branch point and down to tiny angles: within 3 ulp of the scalar type.
TEMPLATE_TEST_CASE("quaternion_exp's small-angle series is exact to rounding", "[geometry]", float, double) {
  using T = TestType;
  Rng rng(11);
  const long double eps = std::numeric_limits<T>::epsilon();
  long double worst = 0;
  for (int i = 0; i < 20000; ++i) {
    const double angle = i < 10000 ? 0.1 * std::pow(10.0, -8.0 * rng.uniform(0, 1)) : rng.uniform(0.09, 0.11);
    const gust::Vec3<T> v = (angle * rng.unit_vector()).cast<T>();
    const gust::Quat<T> q = gust::quaternion_exp(v);
    const long double vx = v(0), vy = v(1), vz = v(2);
    const long double th = std::sqrt(vx * vx + vy * vy + vz * vz);
    const long double w = std::cos(th / 2), k = th > 0 ? std::sin(th / 2) / th : 0.5L;
    worst = std::max(worst, std::fabs(static_cast<long double>(q.w()) - w));
    const long double comps[3] = {vx, vy, vz};
    const T qv[3] = {q.x(), q.y(), q.z()};
    for (int j = 0; j < 3; ++j)
      if (comps[j] != 0) worst = std::max(worst, std::fabs(static_cast<long double>(qv[j]) / (k * comps[j]) - 1));
  }
  INFO("worst error " << static_cast<double>(worst / eps) << " ulp");
  CHECK(worst <= 3 * eps);  // in double, a series without its h⁸ term is 4.4 ulp off at the branch point
}

TEMPLATE_TEST_CASE("MRP <-> quaternion with shadow-set switching", "[geometry]", float, double) {
  using T = TestType;
  Rng rng(5);
  for (const auto& q_d : quaternion_samples(rng)) {
    const gust::Quat<T> q = q_d.cast<T>();
    const gust::Vec3<T> s = gust::mrp_from_quaternion(q);
    REQUIRE(s.norm() <= T(1) + tol<T>());  // principal set after the switch
    REQUIRE(rotation_angle(to_d(gust::quaternion_from_mrp(s)), q_d) < loose_tol<T>());
    if (s.norm() > T(1e-3)) {
      const gust::Vec3<T> sh = gust::mrp_shadow(s);
      REQUIRE(sh.norm() >= T(1) - tol<T>());
      REQUIRE(rotation_angle(to_d(gust::quaternion_from_mrp(sh)), q_d) < loose_tol<T>());
      // At |σ| = 1 (a half turn) both MRPs are principal; elsewhere the switch is unique.
      if (s.norm() < T(0.99)) REQUIRE(rel_error(gust::mrp_principal(sh), s) < loose_tol<T>());
    }
  }
}

TEMPLATE_TEST_CASE("boxplus / boxminus properties", "[geometry]", float, double) {
  using T = TestType;
  Rng rng(6);
  const auto qs = quaternion_samples(rng);
  for (std::size_t i = 0; i + 1 < qs.size(); ++i) {
    const gust::Quat<T> q = qs[i].cast<T>(), p = qs[i + 1].cast<T>();
    const gust::Vec3<T> d = gust::boxminus(p, q);
    REQUIRE(d.norm() <= T(4) + tol<T>());
    REQUIRE(rotation_angle(to_d(gust::boxplus(q, d)), to_d(p)) < loose_tol<T>());  // q ⊞ (p ⊟ q) = p
    REQUIRE(rel_error(gust::boxminus(q, q), gust::Vec3<T>::Zero()) < tol<T>());
  }
  for (int i = 0; i < kSamples; ++i) {
    const gust::Quat<T> q = rng.quaternion().cast<T>();
    // δ inside the principal ball (rotation < 180°): (q ⊞ δ) ⊟ q = δ.
    const double r = i < 100 ? rng.uniform(0, 1e-8) : rng.uniform(0, 3.9);
    const gust::Vec3<T> d = (r * rng.unit_vector()).cast<T>();
    REQUIRE(rel_error(gust::boxminus(gust::boxplus(q, d), q), d) < loose_tol<T>());
  }
  // For small δ the chart is the rotation vector: δ ≈ log(q⁻¹ ⊗ (q ⊞ δ)).
  const gust::Vec3<T> small(T(1e-4), T(-2e-4), T(3e-4));
  const gust::Quat<T> q0 = rng.quaternion().cast<T>();
  REQUIRE(rel_error(gust::quaternion_log(gust::Quat<T>(q0.conjugate() * gust::boxplus(q0, small))), small) <
          1e-7 + tol<T>());
}

TEMPLATE_TEST_CASE("frame conversions ENU/FLU <-> NED/FRD", "[geometry]", float, double) {
  using T = TestType;
  Rng rng(7);
  for (int i = 0; i < kSamples; ++i) {
    const gust::Quat<T> q_enu_flu = rng.quaternion().cast<T>();
    const gust::Vec3<T> v_B = rng.vec<3>(-3, 3).cast<T>();
    const gust::Quat<T> q_ned_frd = gust::attitude_enu_flu_to_ned_frd(q_enu_flu);
    // The same physical vector, expressed in either pair of frames, rotates consistently.
    REQUIRE(rel_error(q_ned_frd * gust::flu_to_frd(v_B), gust::enu_to_ned(gust::Vec3<T>(q_enu_flu * v_B))) <
            10 * tol<T>());
    REQUIRE(rotation_angle(to_d(gust::attitude_ned_frd_to_enu_flu(q_ned_frd)), to_d(q_enu_flu)) <
            loose_tol<T>());
    REQUIRE(rel_error(gust::ned_to_enu(gust::enu_to_ned(v_B)), v_B) == 0.0);
    REQUIRE(rel_error(gust::frd_to_flu(gust::flu_to_frd(v_B)), v_B) == 0.0);
  }
  // Level, facing east in ENU = yaw +90° in NED; nose-up pitch keeps its physical meaning.
  const gust::Vec3<T> e_ned = gust::euler_enu_flu_to_ned_frd(gust::Vec3<T>(T(0), T(-0.2), T(0)));
  REQUIRE(e_ned(0) == Approx(0).margin(1e-5));
  REQUIRE(e_ned(1) == Approx(0.2).margin(1e-5));
  REQUIRE(e_ned(2) == Approx(EIGEN_PI / 2).margin(1e-5));
  const gust::Vec3<T> back = gust::euler_ned_frd_to_enu_flu(e_ned);
  REQUIRE(back(1) == Approx(-0.2).margin(1e-5));
  REQUIRE(back(2) == Approx(0).margin(1e-5));
}

// ---------------------------------------------------------------------------------------
// Jacobians against central differences. Analytic values are computed in T and compared
// with a double-precision numerical reference.
namespace {
template <typename T>
double jac_tol() {
  return std::is_same<T, double>::value ? 1e-6 : 2e-4;
}

enum class Where { kIdentity, kNearIdentity, kRandom };

Eigen::Vector3d sample_point(Rng& rng, Where w, double random_scale) {
  switch (w) {
    case Where::kIdentity: return Eigen::Vector3d::Zero();
    case Where::kNearIdentity: return 1e-8 * rng.unit_vector();
    case Where::kRandom: break;
  }
  return rng.uniform(0.05, 1.0) * random_scale * rng.unit_vector();
}

Eigen::Vector3d qminus(const Eigen::Quaterniond& y, const Eigen::Quaterniond& y0) {
  return gust::quaternion_log(Eigen::Quaterniond(y0.conjugate() * y));
}
Eigen::Quaterniond qplus(const Eigen::Quaterniond& q, const Eigen::Vector3d& d) {
  return q * gust::quaternion_exp(d);
}
}  // namespace

TEMPLATE_TEST_CASE("Euler Jacobians match central differences", "[geometry][jacobian]", float, double) {
  using T = TestType;
  Rng rng(8);
  for (int i = 0; i < kSamples; ++i) {
    Eigen::Vector3d e(rng.uniform(-M_PI, M_PI), rng.uniform(-80, 80) * M_PI / 180, rng.uniform(-M_PI, M_PI));
    if (i == 0) e.setZero();
    if (i == 1) e = 1e-8 * rng.unit_vector();
    const Eigen::Vector3d a = rng.vec<3>(-3, 3), w = rng.vec<3>(-3, 3);
    const auto J_num_R = gust::numerical_jacobian(
        [&](const Eigen::Vector3d& x) -> Eigen::Vector3d { return gust::rotation_from_euler(x) * a; }, e);
    const auto J_num_Rt = gust::numerical_jacobian(
        [&](const Eigen::Vector3d& x) -> Eigen::Vector3d {
          return gust::rotation_from_euler(x).transpose() * a;
        },
        e);
    const auto J_num_W = gust::numerical_jacobian(
        [&](const Eigen::Vector3d& x) -> Eigen::Vector3d {
          return gust::euler_rates_from_body_rates_matrix(x) * w;
        },
        e);
    const gust::Vec3<T> eT = e.cast<T>(), aT = a.cast<T>(), wT = w.cast<T>();
    REQUIRE(rel_error(gust::jacobian_rotated_vector_euler(eT, aT).template cast<double>(), J_num_R) < jac_tol<T>());
    REQUIRE(rel_error(gust::jacobian_inverse_rotated_vector_euler(eT, aT).template cast<double>(), J_num_Rt) <
            jac_tol<T>());
    // W has 1/cos²θ terms: scale the tolerance by the conditioning at this pitch.
    const double c2 = std::cos(e(1)) * std::cos(e(1));
    REQUIRE(rel_error(gust::jacobian_euler_rates_euler(eT, wT).template cast<double>(), J_num_W) <
            jac_tol<T>() / c2);
  }
}

TEMPLATE_TEST_CASE("SO(3) and MRP-chart Jacobians match central differences", "[geometry][jacobian]", float,
                   double) {
  using T = TestType;
  Rng rng(9);
  for (Where where : {Where::kIdentity, Where::kNearIdentity, Where::kRandom}) {
    const int n = where == Where::kRandom ? kSamples : 20;
    for (int i = 0; i < n; ++i) {
      // Right Jacobian of exp (|θ| < π − margin).
      const Eigen::Vector3d th = sample_point(rng, where, 3.0);
      const auto J_exp = gust::numerical_jacobian_manifold<3, 3, double>(
          [](const Eigen::Vector3d& x) { return gust::quaternion_exp(x); }, th,
          [](const Eigen::Vector3d& x, const Eigen::Vector3d& d) -> Eigen::Vector3d { return x + d; }, qminus);
      const gust::Vec3<T> thT = th.cast<T>();
      REQUIRE(rel_error(gust::so3_right_jacobian(thT).template cast<double>(), J_exp) < jac_tol<T>());
      REQUIRE(rel_error((gust::so3_right_jacobian_inverse(thT) * gust::so3_right_jacobian(thT)).template cast<double>(),
                        Eigen::Matrix3d::Identity()) < jac_tol<T>());

      // Right Jacobian of the MRP chart (|δ| < 4, i.e. below 180°).
      const Eigen::Vector3d d = sample_point(rng, where, 3.5);
      const auto J_chart = gust::numerical_jacobian_manifold<3, 3, double>(
          [](const Eigen::Vector3d& x) { return gust::quaternion_from_chart(x); }, d,
          [](const Eigen::Vector3d& x, const Eigen::Vector3d& dd) -> Eigen::Vector3d { return x + dd; }, qminus);
      const gust::Vec3<T> dT = d.cast<T>();
      REQUIRE(rel_error(gust::chart_right_jacobian(dT).template cast<double>(), J_chart) < jac_tol<T>());
      REQUIRE(rel_error((gust::chart_right_jacobian_inverse(dT) * gust::chart_right_jacobian(dT)).template cast<double>(),
                        Eigen::Matrix3d::Identity()) < jac_tol<T>());

      // Algebraic MRP Jacobians.
      const Eigen::Vector3d s = d / 4.0;
      const auto J_qs = gust::numerical_jacobian(
          [](const Eigen::Vector3d& x) -> Eigen::Vector4d { return gust::quaternion_from_mrp(x).coeffs(); }, s);
      REQUIRE(rel_error(gust::jacobian_quaternion_mrp(gust::Vec3<T>(s.cast<T>())).template cast<double>(), J_qs) <
              jac_tol<T>());
      const Eigen::Quaterniond qs = gust::quaternion_from_mrp(s);
      const Eigen::Vector4d qc = (where == Where::kRandom && i % 2 == 1) ? Eigen::Vector4d(-qs.coeffs())
                                                                         : Eigen::Vector4d(qs.coeffs());
      const auto J_sq = gust::numerical_jacobian(
          [](const Eigen::Vector4d& c) -> Eigen::Vector3d {
            return gust::mrp_from_quaternion(Eigen::Quaterniond(c(3), c(0), c(1), c(2)));
          },
          qc, 1e-7);
      const gust::Quat<T> qcT(T(qc(3)), T(qc(0)), T(qc(1)), T(qc(2)));
      REQUIRE(rel_error(gust::jacobian_mrp_quaternion(qcT).template cast<double>(), J_sq) < jac_tol<T>());

      // boxplus / boxminus tangent Jacobians.
      const Eigen::Quaterniond q = where == Where::kRandom ? rng.quaternion() : Eigen::Quaterniond::Identity();
      const auto J_bp_q = gust::numerical_jacobian_manifold<3, 3, double>(
          [&](const Eigen::Quaterniond& x) { return gust::boxplus(x, d); }, q, qplus, qminus);
      const auto J_bp_d = gust::numerical_jacobian_manifold<3, 3, double>(
          [&](const Eigen::Vector3d& x) { return gust::boxplus(q, x); }, d,
          [](const Eigen::Vector3d& x, const Eigen::Vector3d& dd) -> Eigen::Vector3d { return x + dd; }, qminus);
      gust::Mat3<T> Jq, Jd;
      gust::boxplus_jacobians(q.cast<T>(), dT, &Jq, &Jd);
      REQUIRE(rel_error(Jq.template cast<double>(), J_bp_q) < jac_tol<T>());
      REQUIRE(rel_error(Jd.template cast<double>(), J_bp_d) < jac_tol<T>());

      const Eigen::Quaterniond p = gust::boxplus(q, d);
      const auto J_bm_p = gust::numerical_jacobian_manifold<3, 3, double>(
          [&](const Eigen::Quaterniond& x) -> Eigen::Vector3d { return gust::boxminus(x, q); }, p, qplus,
          [](const Eigen::Vector3d& y, const Eigen::Vector3d& y0) -> Eigen::Vector3d { return y - y0; });
      const auto J_bm_q = gust::numerical_jacobian_manifold<3, 3, double>(
          [&](const Eigen::Quaterniond& x) -> Eigen::Vector3d { return gust::boxminus(p, x); }, q, qplus,
          [](const Eigen::Vector3d& y, const Eigen::Vector3d& y0) -> Eigen::Vector3d { return y - y0; });
      gust::Mat3<T> Jp, Jq2;
      gust::boxminus_jacobians(p.cast<T>(), q.cast<T>(), &Jp, &Jq2);
      // Near 180° the chart stretches (|δ| → 4): scale by the chart's conditioning.
      const double cond = 1.0 + std::pow(d.norm() / 4.0, 2) / (1.0 - std::pow(d.norm() / 4.0, 2) + 1e-12);
      REQUIRE(rel_error(Jp.template cast<double>(), J_bm_p) < jac_tol<T>() * cond);
      REQUIRE(rel_error(Jq2.template cast<double>(), J_bm_q) < jac_tol<T>() * cond);
    }
  }
}

// Every member of the templates compiles for both scalar types.
template Eigen::Matrix3f gust::skew(const Eigen::MatrixBase<Eigen::Vector3f>&);
template Eigen::Quaternionf gust::integrate_body_rate(const Eigen::Quaternionf&,
                                                      const Eigen::MatrixBase<Eigen::Vector3f>&, float);
