// The paper's force/torque disturbance EKF (§III-A): state x = [p v φ θ ψ ω_B f_ext η_ext,B]
// (18), input u = [T̂ η̂_prop] (4), measurement z = [p̃ ṽ φ̃ θ̃ ψ̃ ω̃] (12), the rigid-body
// dynamics of §II-A with Euler angles (gust/model/rigid_body.hpp) discretised by forward Euler,
//   x_{k+1} = x_k + dt·f(x_k, u_k),   f_ext and η_ext Gaussian random walks,
// analytic Jacobian F = I + dt·A from RigidBody::euler_jacobians, Q = diag(σ²)·dt, R diagonal.
// The prediction computes F P Fᵀ by 3×3 blocks (A has 9 non-zero blocks out of 36) and the
// update runs sequential scalar updates (H selects states, R is diagonal): no matrix inverse.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "gust/core/exceptions.hpp"
#include "gust/core/index.hpp"
#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/detail/disturbance_filter_base.hpp"
#include "gust/detail/kalman_update.hpp"
#include "gust/estimation/disturbance_model.hpp"
#include "gust/estimation/ekf.hpp"
#include "gust/geometry/so3.hpp"
#include "gust/model/rigid_body.hpp"

namespace gust {

/// Process model of the disturbance EKF (a model for gust::Ekf).
template <typename S = double>
struct DisturbanceEkfModel {
  using Scalar = S;
  static constexpr int kStateDim = dist_idx::kDim;
  static constexpr int kInputDim = dist_input_idx::kDim;
  using State = Vec<Scalar, kStateDim>;
  using Tangent = State;
  using Input = DisturbanceInput<Scalar>;
  using Covariance = Mat<Scalar, kStateDim, kStateDim>;
  using InputJacobian = Mat<Scalar, kStateDim, kInputDim>;

  RigidBody<Scalar> body{};
  Tangent q_density = Tangent::Constant(Scalar(1e-4));  ///< σ² per state: Q = q_density · dt
  Scalar max_thrust = Scalar(1e3);
  Scalar max_torque = Scalar(1e2);
  DisturbanceStateLimits<Scalar> limits{};

  static DisturbanceEkfModel from_config(const DisturbanceFilterConfig<Scalar>& cfg) {
    DisturbanceEkfModel m;
    m.body = RigidBody<Scalar>(cfg.body);
    m.q_density = cfg.process_noise_density();
    m.max_thrust = cfg.max_thrust;
    m.max_torque = cfg.max_torque;
    m.limits = DisturbanceStateLimits<Scalar>::from_config(cfg);
    return m;
  }

  Wrench<Scalar> wrench(const State& x, const Input& u) const {
    Wrench<Scalar> w;
    w.thrust = u(dist_input_idx::thrust.start);
    w.eta_prop_B = seg(u, dist_input_idx::torque);
    w.f_ext_W = seg(x, dist_idx::force);
    w.eta_ext_B = seg(x, dist_idx::torque);
    return w;
  }

  /// Continuous-time ẋ = f(x, u): RigidBody's Euler form, ḟ_ext = η̇_ext = 0.
  State derivative(const State& x, const Input& u) const {
    State dx;
    dx.template head<rb_idx::kDim>() =
        body.euler_derivative(x.template head<rb_idx::kDim>(), wrench(x, u));
    seg(dx, dist_idx::force).setZero();
    seg(dx, dist_idx::torque).setZero();
    return dx;
  }

  /// Forward Euler: x + dt·f(x, u).
  State transition(const State& x, const Input& u, Scalar dt) const {
    return x + dt * derivative(x, u);
  }

  /// A = ∂f/∂x and B = ∂f/∂u of the continuous dynamics (either pointer may be null).
  void continuous_jacobians(const State& x, const Input& u, Covariance* A, InputJacobian* B) const {
    Mat<Scalar, 12, 12> J_x;
    Mat<Scalar, 12, 4> J_u;
    Mat<Scalar, 12, 6> J_d;
    body.euler_jacobians(x.template head<rb_idx::kDim>(), wrench(x, u), A ? &J_x : nullptr,
                         B ? &J_u : nullptr, A ? &J_d : nullptr);
    if (A != nullptr) {
      A->setZero();
      A->template topLeftCorner<12, 12>() = J_x;
      A->template block<12, 6>(0, dist_idx::force.start) = J_d;
    }
    if (B != nullptr) {
      B->setZero();
      B->template topRows<12>() = J_u;
    }
  }

  /// F = ∂x_{k+1}/∂x_k = I + dt·A.
  void transition_jacobian(const State& x, const Input& u, Scalar dt, Covariance& F) const {
    continuous_jacobians(x, u, &F, nullptr);
    F *= dt;
    F.diagonal().array() += Scalar(1);
  }

  /// P_out = F P Fᵀ by blocks (gust::Ekf caps it and adds Q). With F = I + G, G = dt·A, whose
  /// non-zero 3×3 blocks are
  /// G_pv = dt I, G_ve, G_vf = dt/m I, G_ee, G_eω, G_ωω, G_ωη = dt J⁻¹ (rows f, η are zero):
  ///   F P Fᵀ = P + Z + Zᵀ + G Z,   Z = P Gᵀ,
  /// where Z has non-zero columns only for [p v e ω] (12) and G Z only the 12×12 block of
  /// those rows and columns. Z is built from contiguous column blocks of P; only the lower
  /// triangle of the sum is formed (all that gust::Ekf reads of P_out).
  void predict_covariance(const State& x, const Input& u, Scalar dt, const Covariance& P,
                          Covariance& P_out) const {
    Mat<Scalar, 12, 12> J_x;
    body.euler_jacobians(x.template head<rb_idx::kDim>(), wrench(x, u), &J_x, nullptr, nullptr);
    const Mat3<Scalar> G_ve = dt * blk(J_x, rb_idx::vel, rb_idx::att);
    const Mat3<Scalar> G_ee = dt * blk(J_x, rb_idx::att, rb_idx::att);
    const Mat3<Scalar> G_ew = dt * blk(J_x, rb_idx::att, rb_idx::rate);
    const Mat3<Scalar> G_ww = dt * blk(J_x, rb_idx::rate, rb_idx::rate);
    const Mat3<Scalar> G_wt = dt * body.inertia_inverse();
    const Scalar g_vf = dt / body.mass();
    constexpr int p = dist_idx::pos.start, v = dist_idx::vel.start, e = dist_idx::att.start,
                  w = dist_idx::rate.start, f = dist_idx::force.start, t = dist_idx::torque.start;
    Mat<Scalar, kStateDim, 12> Z;  // P Gᵀ, columns [p v e ω]
    Z.template middleCols<3>(p) = dt * P.template middleCols<3>(v);
    Z.template middleCols<3>(v) = g_vf * P.template middleCols<3>(f);
    add_times_transpose(P.template middleCols<3>(e), G_ve, Z.template middleCols<3>(v));
    Z.template middleCols<3>(e).setZero();
    add_times_transpose(P.template middleCols<3>(e), G_ee, Z.template middleCols<3>(e));
    add_times_transpose(P.template middleCols<3>(w), G_ew, Z.template middleCols<3>(e));
    Z.template middleCols<3>(w).setZero();
    add_times_transpose(P.template middleCols<3>(w), G_ww, Z.template middleCols<3>(w));
    add_times_transpose(P.template middleCols<3>(t), G_wt, Z.template middleCols<3>(w));
    Mat<Scalar, 12, 12> W;  // G Z, rows [p v e ω]
    W.template middleRows<3>(p) = dt * Z.template middleRows<3>(v);
    W.template middleRows<3>(v).noalias() = G_ve * Z.template middleRows<3>(e) + g_vf * Z.template middleRows<3>(f);
    W.template middleRows<3>(e).noalias() = G_ee * Z.template middleRows<3>(e) + G_ew * Z.template middleRows<3>(w);
    W.template middleRows<3>(w).noalias() = G_ww * Z.template middleRows<3>(w) + G_wt * Z.template middleRows<3>(t);
    assemble_lower<0>(P, Z, W, P_out);
  }

  Tangent process_noise_diagonal(const State&, const Input&, Scalar dt) const { return q_density * dt; }

  Status check_input(const Input& u) const {
    if (!(std::abs(u(0)) <= max_thrust)) return Status::kInvalidArgument;
    for (int i = 1; i < 4; ++i)
      if (!(std::abs(u(i)) <= max_torque)) return Status::kInvalidArgument;
    return Status::kOk;
  }

  /// Keeps the state in its domain (the Euler angles are canonicalised by normalize()).
  bool saturate(State& x) const {
    bool c = detail::clip(seg(x, dist_idx::pos), limits.position);
    c |= detail::clip(seg(x, dist_idx::vel), limits.velocity);
    c |= detail::clip(seg(x, dist_idx::rate), limits.rate);
    c |= detail::clip(seg(x, dist_idx::force), limits.force);
    c |= detail::clip(seg(x, dist_idx::torque), limits.torque);
    return c;
  }

  /// Canonical Euler angles: φ, ψ wrapped to (−π, π]; past gimbal lock (|θ| > π/2) the same
  /// attitude is re-expressed as (φ + π, ±π − θ, ψ + π), whose Jacobian negates θ's row and
  /// column of P.
  void normalize(State& x, Covariance& P) const {
    const int t = dist_idx::att.start + 1;
    const Scalar half_pi = Scalar(EIGEN_PI / 2);
    Scalar& theta = x(t);
    if (theta > half_pi || theta < -half_pi) {
      theta = wrap_pi(theta);
      if (theta > half_pi || theta < -half_pi) {
        theta = (theta > Scalar(0) ? Scalar(EIGEN_PI) : Scalar(-EIGEN_PI)) - theta;
        x(t - 1) += Scalar(EIGEN_PI);
        x(t + 1) += Scalar(EIGEN_PI);
        P.row(t) *= Scalar(-1);
        P.col(t) *= Scalar(-1);
      }
    }
    x(t - 1) = wrap_pi(x(t - 1));
    x(t + 1) = wrap_pi(x(t + 1));
  }

 private:
  // out += in · Gᵀ for an 18×3 column block and a 3×3 G, as column axpys.
  template <class In, class Out>
  static void add_times_transpose(const In& in, const Mat3<Scalar>& G, Out out) {
    for (int c = 0; c < 3; ++c)
      out.col(c) += G(c, 0) * in.col(0) + G(c, 1) * in.col(1) + G(c, 2) * in.col(2);
  }
  // Lower triangle of P + Z + Zᵀ + W, column B at a time (fixed-size segments).
  template <int B>
  static void assemble_lower(const Covariance& P, const Mat<Scalar, kStateDim, 12>& Z,
                             const Mat<Scalar, 12, 12>& W, Covariance& out) {
    if constexpr (B < kStateDim) {
      constexpr int R = kStateDim - B;
      if constexpr (B < 12) {
        out.template block<R, 1>(B, B) = P.template block<R, 1>(B, B) + Z.template block<R, 1>(B, B);
        out.template block<12 - B, 1>(B, B) +=
            Z.template block<1, 12 - B>(B, B).transpose() + W.template block<12 - B, 1>(B, B);
      } else {
        out.template block<R, 1>(B, B) = P.template block<R, 1>(B, B);
      }
      assemble_lower<B + 1>(P, Z, W, out);
    }
  }
};

/// The disturbance EKF with its measurement groups (a front end for gust::Ekf).
template <typename Scalar = double>
class DisturbanceEkf
    : public detail::DisturbanceFilterBase<Ekf<DisturbanceEkfModel<Scalar>>, dist_idx::rate.start,
                                           dist_idx::force.start, dist_idx::torque.start> {
  using Base = detail::DisturbanceFilterBase<Ekf<DisturbanceEkfModel<Scalar>>, dist_idx::rate.start,
                                             dist_idx::force.start, dist_idx::torque.start>;

 public:
  using typename Base::Config;
  using typename Base::Covariance;
  using typename Base::Input;
  using typename Base::Measurement;
  using typename Base::State;
  using Model = DisturbanceEkfModel<Scalar>;
  using PositionModel = DirectVectorMeasurement<Scalar, dist_idx::pos.start, dist_idx::pos.start>;
  using VelocityModel = DirectVectorMeasurement<Scalar, dist_idx::vel.start, dist_idx::vel.start>;
  using AttitudeModel = EulerAttitudeMeasurement<Scalar, dist_idx::att.start>;
  using RateModel = DirectVectorMeasurement<Scalar, dist_idx::rate.start, dist_idx::rate.start>;
  static constexpr AttitudeForm kAttitudeForm = AttitudeForm::kEuler;

  explicit DisturbanceEkf(const Config& cfg = Config())
      : Base(cfg, Model::from_config(validated(cfg)), cfg.filter_config()),
        pos_(Base::template make_group<PositionModel>(cfg.meas_sigma_pos, cfg.gate_pos)),
        vel_(Base::template make_group<VelocityModel>(cfg.meas_sigma_vel, cfg.gate_vel)),
        att_(Base::template make_group<AttitudeModel>(cfg.meas_sigma_att, cfg.gate_att)),
        rate_(Base::template make_group<RateModel>(cfg.meas_sigma_rate, cfg.gate_rate)) {
    pos_.max_abs = cfg.max_position;
    vel_.max_abs = cfg.max_velocity;
    rate_.max_abs = cfg.max_rate;
  }

  using Base::initialize;
  /// Starts at the measured kinematic state with f̂ = η̂ = 0; absent components start at 0
  /// with variance init_sigma_unmeasured².
  Status initialize(const Measurement& z) noexcept {
    const MeasurementMask m = z.mask;
    State x = State::Zero();
    const Vec3<Scalar> e = dist_meas::group_bits(m, dist_meas::kAttitude) ? z.euler() : Vec3<Scalar>::Zero();
    const Status checks[4] = {pos_.check(z.p_W, dist_meas::group_bits(m, 0)),
                              vel_.check(z.v_W, dist_meas::group_bits(m, 1)),
                              att_.check(e, dist_meas::group_bits(m, 2)),
                              rate_.check(z.omega_B, dist_meas::group_bits(m, 3))};
    for (const Status s : checks)
      if (s != Status::kOk) return s;
    const Vec3<Scalar>* src[4] = {&z.p_W, &z.v_W, &e, &z.omega_B};
    for (int g = 0; g < 4; ++g)
      for (int i = 0; i < 3; ++i)
        if (mask_has(m, 3 * g + i)) x(3 * g + i) = (*src[g])(i);
    return Base::initialize(x, this->cfg_.initial_covariance(m));
  }

  /// Fuses the present groups of z (position, velocity, Euler attitude, rates), each with its
  /// own gate; returns the most severe group status.
  Status update(const Measurement& z) noexcept {
    const MeasurementMask m = z.mask;
    Status s = this->update_group(dist_meas::kPosition, pos_, z.p_W, dist_meas::group_bits(m, 0), m);
    s = worst(s, this->update_group(dist_meas::kVelocity, vel_, z.v_W, dist_meas::group_bits(m, 1), m));
    const MeasurementMask ab = dist_meas::group_bits(m, dist_meas::kAttitude);
    if (ab != 0u) s = worst(s, this->update_group(dist_meas::kAttitude, att_, z.euler(), ab, m));
    else this->update_group(dist_meas::kAttitude, att_, Vec3<Scalar>::Zero().eval(), 0u, m);
    s = worst(s, this->update_group(dist_meas::kRate, rate_, z.omega_B, dist_meas::group_bits(m, 3), m));
    return this->finish_update(s);
  }

  /// predict(u, dt) then update(z) (the update runs even if the prediction was rejected).
  Status step(const Input& u, Scalar dt, const Measurement& z) noexcept {
    const Status sp = this->predict(u, dt);
    return worst(sp, update(z));
  }

  PositionModel& position_model() noexcept { return pos_; }
  VelocityModel& velocity_model() noexcept { return vel_; }
  AttitudeModel& attitude_model() noexcept { return att_; }
  RateModel& rate_model() noexcept { return rate_; }

 private:
  PositionModel pos_;
  VelocityModel vel_;
  AttitudeModel att_;
  RateModel rate_;
};

}  // namespace gust
