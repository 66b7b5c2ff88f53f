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

#include "gust/core/index.hpp"
#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/estimation/detail/disturbance_filter_base.hpp"
#include "gust/estimation/detail/kalman_update.hpp"
#include "gust/estimation/disturbance_model.hpp"
#include "gust/estimation/ekf.hpp"
#include "gust/geometry/so3.hpp"
#include "gust/model/rigid_body.hpp"
#include "gust/numerics/covariance.hpp"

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
    const auto J = body.euler_jacobian_blocks(x.template head<rb_idx::kDim>(), u(dist_input_idx::thrust.start));
    Mat3<Scalar> G[5];  // G_ve, G_ee, G_eω, G_ωω, G_ωη
    G[0] = dt * J.vel_att;
    G[1] = dt * J.att_att;
    G[2] = dt * J.att_rate;
    G[3] = dt * J.rate_rate;
    G[4] = dt * body.inertia_inverse();
    const Scalar g_vf = dt / body.mass();
    constexpr int N = kStateDim;
    constexpr int p = dist_idx::pos.start, v = dist_idx::vel.start, e = dist_idx::att.start,
                  w = dist_idx::rate.start, f = dist_idx::force.start, t = dist_idx::torque.start;
    // Z = P Gᵀ, columns [p v e ω]: each a combination of three or six columns of P.
    Mat<Scalar, N, 12> Z;
    const Scalar* Pd = P.data();
    for (int c = 0; c < 3; ++c) {
      const Scalar *Pv = Pd + (v + c) * N, *Pf = Pd + (f + c) * N;
      const Scalar *Pe = Pd + e * N, *Pw = Pd + w * N, *Pt = Pd + t * N;
      Scalar* Zp = Z.data() + (p + c) * N;
      Scalar* Zv = Z.data() + (v + c) * N;
      Scalar* Ze = Z.data() + (e + c) * N;
      Scalar* Zw = Z.data() + (w + c) * N;
      const Mat3<Scalar>&G_ve = G[0], &G_ee = G[1], &G_ew = G[2], &G_ww = G[3], &G_wt = G[4];
      for (int r = 0; r < N; ++r) {
        Zp[r] = dt * Pv[r];
        Zv[r] = g_vf * Pf[r] + ((G_ve(c, 0) * Pe[r] + G_ve(c, 1) * Pe[N + r]) + G_ve(c, 2) * Pe[2 * N + r]);
        Ze[r] = ((G_ee(c, 0) * Pe[r] + G_ee(c, 1) * Pe[N + r]) + G_ee(c, 2) * Pe[2 * N + r]) +
                ((G_ew(c, 0) * Pw[r] + G_ew(c, 1) * Pw[N + r]) + G_ew(c, 2) * Pw[2 * N + r]);
        Zw[r] = ((G_ww(c, 0) * Pw[r] + G_ww(c, 1) * Pw[N + r]) + G_ww(c, 2) * Pw[2 * N + r]) +
                ((G_wt(c, 0) * Pt[r] + G_wt(c, 1) * Pt[N + r]) + G_wt(c, 2) * Pt[2 * N + r]);
      }
    }
    // W = G Z on the rows [p v e ω], lower triangle: W(:, j) = G Z(:, j) by 3-row blocks.
    Mat<Scalar, 12, 12> W;
    for (int j = 0; j < 12; ++j) {
      const Scalar* z = Z.data() + j * N;
      for (int b = j / 3; b < 4; ++b)
        for (int a = 0; a < 3; ++a) {
          Scalar s;
          if (b == 0) {
            s = dt * z[v + a];
          } else if (b == 1) {
            s = ((G[0](a, 0) * z[e] + G[0](a, 1) * z[e + 1]) + G[0](a, 2) * z[e + 2]) + g_vf * z[f + a];
          } else if (b == 2) {
            s = ((G[1](a, 0) * z[e] + G[1](a, 1) * z[e + 1]) + G[1](a, 2) * z[e + 2]) +
                ((G[2](a, 0) * z[w] + G[2](a, 1) * z[w + 1]) + G[2](a, 2) * z[w + 2]);
          } else {
            s = ((G[3](a, 0) * z[w] + G[3](a, 1) * z[w + 1]) + G[3](a, 2) * z[w + 2]) +
                ((G[4](a, 0) * z[t] + G[4](a, 1) * z[t + 1]) + G[4](a, 2) * z[t + 2]);
          }
          W(3 * b + a, j) = s;
        }
    }
    assemble_lower(P, Z, W, P_out);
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
  // Lower triangle of P + Z + Zᵀ + W (Z and W have the 12 columns [p v e ω]).
  static void assemble_lower(const Covariance& P, const Mat<Scalar, kStateDim, 12>& Z,
                             const Mat<Scalar, 12, 12>& W, Covariance& out) {
    GUST_UNROLL
    for (int j = 0; j < 12; ++j) {
      for (int i = j; i < kStateDim; ++i) out(i, j) = P(i, j) + Z(i, j);
      for (int i = j; i < 12; ++i) out(i, j) += Z(j, i) + W(i, j);
    }
    for (int j = 12; j < kStateDim; ++j)
      for (int i = j; i < kStateDim; ++i) out(i, j) = P(i, j);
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
      : Base(cfg, Model::from_config(cfg), cfg.filter_config()),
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
