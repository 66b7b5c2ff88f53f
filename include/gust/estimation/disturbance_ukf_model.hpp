// Process model of the paper's disturbance UKF (§III-B), a model for gust::Ukf: the EKF's state
// with the attitude as a unit quaternion, x = [p v q w f_ext η_ext,B] (19 stored numbers, 18
// tangent dimensions; with GyroBias also b_g, 22 and 21; w = ω_B + b_g), the attitude tangent
// being the MRP chart δ of gust/geometry/mrp.hpp (Crassidis & Markley 2003, Tagliabue et al.
// 2017). Dynamics: the EKF's discretisation of the translation and rate dynamics
// (RigidBody::quaternion_derivative; forward Euler, with the position's ½dt² v̇ term, see
// disturbance_ekf_model.hpp) and the discrete quaternion propagation of Crassidis &
// Markley 2003, q_{k+1} = q_k ⊗ exp(ω_k dt) (integrate_body_rate), with ω = w − b_g.
//
// Structure used by gust::Ukf (exact, see ukf.hpp): only the attitude, the rates (and the bias)
// enter the transition nonlinearly; p, v, f_ext, η_ext enter affinely with
//   B: p ← p + dt v + ½dt²/m f_ext,  v ← v + dt/m f_ext,  w ← w + dt J⁻¹ η_ext,  f ← f,  η ← η,
// so the prediction needs 13 (19) sigma-point propagations instead of 37 (43).
#pragma once

#include <array>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/core/index.hpp"
#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/estimation/disturbance_config.hpp"
#include "gust/estimation/disturbance_layout.hpp"
#include "gust/estimation/measurement_models.hpp"
#include "gust/geometry/mrp.hpp"
#include "gust/geometry/so3.hpp"
#include "gust/model/rigid_body.hpp"

namespace gust {

namespace detail {
template <bool GyroBias>
constexpr auto ukf_nonlinear_indices() {
  constexpr int a = dist_idx::att.start, r = dist_idx::rate.start;
  if constexpr (GyroBias) {
    constexpr int b = dist_idx::bias.start;
    return std::array<int, 9>{{a, a + 1, a + 2, r, r + 1, r + 2, b, b + 1, b + 2}};
  } else {
    return std::array<int, 6>{{a, a + 1, a + 2, r, r + 1, r + 2}};
  }
}
}  // namespace detail

template <typename S = double, bool GyroBias = false>
struct DisturbanceUkfModel {
  using Scalar = S;
  static constexpr bool kGyroBias = GyroBias;
  static constexpr int kStateDim = dist_ukf_idx::kDimWith<GyroBias>;
  static constexpr int kTangentDim = dist_idx::kDimWith<GyroBias>;
  static constexpr int kInputDim = dist_input_idx::kDim;
  using State = Vec<Scalar, kStateDim>;
  using Tangent = Vec<Scalar, kTangentDim>;
  using Input = DisturbanceInput<Scalar>;
  using Covariance = Mat<Scalar, kTangentDim, kTangentDim>;
  /// Attitude, rates (and bias) enter nonlinearly; everything else affinely (file comment).
  static constexpr auto kNonlinearIndices = detail::ukf_nonlinear_indices<GyroBias>();
  static constexpr int kLinearDim = 12;  ///< [p v f η]

  RigidBody<Scalar> body{};
  Tangent q_density = Tangent::Constant(Scalar(1e-4));  ///< σ² per tangent coordinate, Q = q·dt
  DisturbanceStateLimits<Scalar> limits{};

  static DisturbanceUkfModel from_config(const DisturbanceFilterConfig<Scalar>& cfg) {
    DisturbanceUkfModel m;
    m.body = RigidBody<Scalar>(cfg.body);
    m.q_density = cfg.template process_noise_density<kTangentDim>();
    m.limits = DisturbanceStateLimits<Scalar>::from_config(cfg);
    return m;
  }

  static Quat<Scalar> attitude(const State& x) {
    Quat<Scalar> q;
    q.coeffs() = seg(x, dist_ukf_idx::quat);
    return q;
  }
  /// b_g (zero without bias states).
  static Vec3<Scalar> gyro_bias(const State& x) {
    if constexpr (GyroBias) return seg(x, dist_ukf_idx::bias);
    else return Vec3<Scalar>::Zero();
  }

  /// Packs [p v q w f η (b)] into the stored vector.
  static State pack(const Vec3<Scalar>& p, const Vec3<Scalar>& v, const Quat<Scalar>& q, const Vec3<Scalar>& w,
                    const Vec3<Scalar>& f, const Vec3<Scalar>& eta, const Vec3<Scalar>& b = Vec3<Scalar>::Zero()) {
    State x;
    seg(x, dist_ukf_idx::pos) = p;
    seg(x, dist_ukf_idx::vel) = v;
    seg(x, dist_ukf_idx::quat) = q.coeffs();
    seg(x, dist_ukf_idx::rate) = w;
    seg(x, dist_ukf_idx::force) = f;
    seg(x, dist_ukf_idx::torque) = eta;
    if constexpr (GyroBias) seg(x, dist_ukf_idx::bias) = b;
    (void)b;
    return x;
  }

  State transition(const State& x, const Input& u, Scalar dt) const {
    RigidBodyState<Scalar> s;
    s.p_W = seg(x, dist_ukf_idx::pos);
    s.v_W = seg(x, dist_ukf_idx::vel);
    s.q_W_B = attitude(x);
    s.omega_B = seg(x, dist_ukf_idx::rate);
    if constexpr (GyroBias) s.omega_B -= seg(x, dist_ukf_idx::bias);
    Wrench<Scalar> w;
    w.thrust = u(dist_input_idx::thrust.start);
    w.eta_prop_B = seg(u, dist_input_idx::torque);
    w.f_ext_W = seg(x, dist_ukf_idx::force);
    w.eta_ext_B = seg(x, dist_ukf_idx::torque);
    const RigidBodyVector<Scalar> d = body.quaternion_derivative(s, w);
    State xn;
    // p + dt v + ½dt² v̇ = p + ½dt (v + v⁺), with v⁺ = v + dt v̇ (ṗ = v).
    seg(xn, dist_ukf_idx::vel) = s.v_W + dt * seg(d, rb_quat_idx::vel);
    seg(xn, dist_ukf_idx::pos) = s.p_W + (Scalar(0.5) * dt) * (s.v_W + seg(xn, dist_ukf_idx::vel));
    seg(xn, dist_ukf_idx::quat) = integrate_body_rate(s.q_W_B, s.omega_B, dt).coeffs();
    seg(xn, dist_ukf_idx::rate) = seg(x, dist_ukf_idx::rate) + dt * seg(d, rb_quat_idx::rate);
    seg(xn, dist_ukf_idx::force) = w.f_ext_W;
    seg(xn, dist_ukf_idx::torque) = w.eta_ext_B;
    if constexpr (GyroBias) seg(xn, dist_ukf_idx::bias) = seg(x, dist_ukf_idx::bias);
    return xn;
  }

  /// x ⊞ δ: vector parts add, q ⊞ δ_att = q ⊗ q(δ_att) (body-frame chart perturbation).
  State boxplus(const State& x, const Tangent& d) const {
    State r;
    seg(r, dist_ukf_idx::pos) = seg(x, dist_ukf_idx::pos) + seg(d, dist_idx::pos);
    seg(r, dist_ukf_idx::vel) = seg(x, dist_ukf_idx::vel) + seg(d, dist_idx::vel);
    seg(r, dist_ukf_idx::quat) = gust::boxplus(attitude(x), seg(d, dist_idx::att)).coeffs();
    seg(r, dist_ukf_idx::rate) = seg(x, dist_ukf_idx::rate) + seg(d, dist_idx::rate);
    seg(r, dist_ukf_idx::force) = seg(x, dist_ukf_idx::force) + seg(d, dist_idx::force);
    seg(r, dist_ukf_idx::torque) = seg(x, dist_ukf_idx::torque) + seg(d, dist_idx::torque);
    if constexpr (GyroBias) seg(r, dist_ukf_idx::bias) = seg(x, dist_ukf_idx::bias) + seg(d, dist_idx::bias);
    return r;
  }

  /// a ⊟ b: vector parts subtract, q_a ⊟ q_b in the chart (shortest rotation).
  Tangent boxminus(const State& a, const State& b) const {
    Tangent d;
    seg(d, dist_idx::pos) = seg(a, dist_ukf_idx::pos) - seg(b, dist_ukf_idx::pos);
    seg(d, dist_idx::vel) = seg(a, dist_ukf_idx::vel) - seg(b, dist_ukf_idx::vel);
    seg(d, dist_idx::att) = gust::boxminus(attitude(a), attitude(b));
    seg(d, dist_idx::rate) = seg(a, dist_ukf_idx::rate) - seg(b, dist_ukf_idx::rate);
    seg(d, dist_idx::force) = seg(a, dist_ukf_idx::force) - seg(b, dist_ukf_idx::force);
    seg(d, dist_idx::torque) = seg(a, dist_ukf_idx::torque) - seg(b, dist_ukf_idx::torque);
    if constexpr (GyroBias) seg(d, dist_idx::bias) = seg(a, dist_ukf_idx::bias) - seg(b, dist_ukf_idx::bias);
    return d;
  }

  Tangent process_noise_diagonal(const State&, const Input&, Scalar dt) const { return q_density * dt; }

  /// out = B C Bᵀ for the conditional covariance C of the linear coordinates, ordered
  /// [p v f η] (the tangent coordinates outside kNonlinearIndices, in increasing order); the
  /// rows and columns of the nonlinear coordinates are zero.
  void propagate_linear_covariance(const Mat<Scalar, kLinearDim, kLinearDim>& C, const Input&, Scalar dt,
                                   Covariance& out) const {
    constexpr int cp = 0, cv = 3, cf = 6, ce = 9;  // blocks of C
    const Scalar dtm = dt / body.mass();
    const Scalar half_dt_dtm = Scalar(0.5) * dt * dtm;  // p's ½dt² v̇ term: ½dt²/m on f_ext
    const Mat3<Scalar> G_we = dt * body.inertia_inverse();
    Mat<Scalar, kTangentDim, kLinearDim> G;  // B C, by row blocks of B
    G.template middleRows<3>(dist_idx::pos.start) = C.template middleRows<3>(cp) + dt * C.template middleRows<3>(cv) +
                                                     half_dt_dtm * C.template middleRows<3>(cf);
    G.template middleRows<3>(dist_idx::vel.start) = C.template middleRows<3>(cv) + dtm * C.template middleRows<3>(cf);
    G.template middleRows<3>(dist_idx::att.start).setZero();
    G.template middleRows<3>(dist_idx::rate.start).noalias() = G_we * C.template middleRows<3>(ce);
    G.template middleRows<3>(dist_idx::force.start) = C.template middleRows<3>(cf);
    G.template middleRows<3>(dist_idx::torque.start) = C.template middleRows<3>(ce);
    if constexpr (GyroBias) G.template middleRows<3>(dist_idx::bias.start).setZero();
    // out = G Bᵀ, by column blocks of Bᵀ.
    out.template middleCols<3>(dist_idx::pos.start) = G.template middleCols<3>(cp) + dt * G.template middleCols<3>(cv) +
                                                      half_dt_dtm * G.template middleCols<3>(cf);
    out.template middleCols<3>(dist_idx::vel.start) = G.template middleCols<3>(cv) + dtm * G.template middleCols<3>(cf);
    out.template middleCols<3>(dist_idx::att.start).setZero();
    out.template middleCols<3>(dist_idx::rate.start).noalias() = G.template middleCols<3>(ce) * G_we.transpose();
    out.template middleCols<3>(dist_idx::force.start) = G.template middleCols<3>(cf);
    out.template middleCols<3>(dist_idx::torque.start) = G.template middleCols<3>(ce);
    if constexpr (GyroBias) out.template middleCols<3>(dist_idx::bias.start).setZero();
  }

  Status check_input(const Input& u) const { return limits.check_input(u); }

  /// Keeps the mean in its domain (the quaternion is kept unit by boxplus/transition).
  bool saturate(State& x) const {
    bool c = detail::clip(seg(x, dist_ukf_idx::pos), limits.position);
    c |= detail::clip(seg(x, dist_ukf_idx::vel), limits.velocity);
    c |= detail::clip(seg(x, dist_ukf_idx::rate), limits.rate);
    c |= detail::clip(seg(x, dist_ukf_idx::force), limits.force);
    c |= detail::clip(seg(x, dist_ukf_idx::torque), limits.torque);
    if constexpr (GyroBias) c |= detail::clip(seg(x, dist_ukf_idx::bias), limits.bias);
    return c;
  }
};

}  // namespace gust
