// The paper's force/torque disturbance UKF (§III-B): the EKF's state with the attitude as a
// unit quaternion, x = [p v q ω_B f_ext η_ext,B] (19 stored numbers, 18 tangent dimensions;
// the attitude tangent is the MRP chart δ of gust/geometry/mrp.hpp, Crassidis & Markley 2003,
// Tagliabue et al. 2017). Dynamics: the EKF's forward-Euler translation and rate dynamics
// (RigidBody::quaternion_derivative) and the discrete quaternion propagation of Crassidis &
// Markley 2003, q_{k+1} = q_k ⊗ exp(ω_k dt) (integrate_body_rate). The same Q, R and H as the
// EKF; the attitude is measured as a quaternion (Euler input is converted) with the
// innovation q̃ ⊟ q̂.
//
// Structure used by gust::Ukf (exact, see ukf.hpp): only the attitude and the rates enter the
// transition nonlinearly; p, v, f_ext, η_ext enter affinely with
//   B: p ← p + dt v,  v ← v + dt/m f_ext,  ω ← ω + dt J⁻¹ η_ext,  f ← f,  η ← η,
// so the prediction needs 13 sigma-point propagations instead of 37.
#pragma once

#include <array>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/core/index.hpp"
#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/estimation/detail/disturbance_filter_base.hpp"
#include "gust/estimation/disturbance_model.hpp"
#include "gust/estimation/ukf.hpp"
#include "gust/geometry/mrp.hpp"
#include "gust/geometry/so3.hpp"
#include "gust/model/rigid_body.hpp"

namespace gust {

/// Process model of the disturbance UKF (a model for gust::Ukf).
template <typename S = double>
struct DisturbanceUkfModel {
  using Scalar = S;
  static constexpr int kStateDim = dist_ukf_idx::kDim;
  static constexpr int kTangentDim = dist_idx::kDim;
  static constexpr int kInputDim = dist_input_idx::kDim;
  using State = Vec<Scalar, kStateDim>;
  using Tangent = Vec<Scalar, kTangentDim>;
  using Input = DisturbanceInput<Scalar>;
  using Covariance = Mat<Scalar, kTangentDim, kTangentDim>;
  /// Attitude and rates enter nonlinearly; everything else affinely (see the file comment).
  static constexpr std::array<int, 6> kNonlinearIndices{{dist_idx::att.start, dist_idx::att.start + 1,
                                                         dist_idx::att.start + 2, dist_idx::rate.start,
                                                         dist_idx::rate.start + 1, dist_idx::rate.start + 2}};
  static constexpr int kLinearDim = kTangentDim - 6;

  RigidBody<Scalar> body{};
  Tangent q_density = Tangent::Constant(Scalar(1e-4));  ///< σ² per tangent coordinate, Q = q·dt
  Scalar max_thrust = Scalar(1e3);
  Scalar max_torque = Scalar(1e2);
  DisturbanceStateLimits<Scalar> limits{};

  static DisturbanceUkfModel from_config(const DisturbanceFilterConfig<Scalar>& cfg) {
    DisturbanceUkfModel m;
    m.body = RigidBody<Scalar>(cfg.body);
    m.q_density = cfg.process_noise_density();
    m.max_thrust = cfg.max_thrust;
    m.max_torque = cfg.max_torque;
    m.limits = DisturbanceStateLimits<Scalar>::from_config(cfg);
    return m;
  }

  static Quat<Scalar> attitude(const State& x) {
    Quat<Scalar> q;
    q.coeffs() = seg(x, dist_ukf_idx::quat);
    return q;
  }

  /// Packs [p v q ω f η] into the stored vector.
  static State pack(const Vec3<Scalar>& p, const Vec3<Scalar>& v, const Quat<Scalar>& q,
                    const Vec3<Scalar>& omega, const Vec3<Scalar>& f, const Vec3<Scalar>& eta) {
    State x;
    seg(x, dist_ukf_idx::pos) = p;
    seg(x, dist_ukf_idx::vel) = v;
    seg(x, dist_ukf_idx::quat) = q.coeffs();
    seg(x, dist_ukf_idx::rate) = omega;
    seg(x, dist_ukf_idx::force) = f;
    seg(x, dist_ukf_idx::torque) = eta;
    return x;
  }

  State transition(const State& x, const Input& u, Scalar dt) const {
    RigidBodyState<Scalar> s;
    s.p_W = seg(x, dist_ukf_idx::pos);
    s.v_W = seg(x, dist_ukf_idx::vel);
    s.q_W_B = attitude(x);
    s.omega_B = seg(x, dist_ukf_idx::rate);
    Wrench<Scalar> w;
    w.thrust = u(dist_input_idx::thrust.start);
    w.eta_prop_B = seg(u, dist_input_idx::torque);
    w.f_ext_W = seg(x, dist_ukf_idx::force);
    w.eta_ext_B = seg(x, dist_ukf_idx::torque);
    const RigidBodyVector<Scalar> d = body.quaternion_derivative(s, w);
    State xn;
    seg(xn, dist_ukf_idx::pos) = s.p_W + dt * d.template segment<3>(0);
    seg(xn, dist_ukf_idx::vel) = s.v_W + dt * d.template segment<3>(3);
    seg(xn, dist_ukf_idx::quat) = integrate_body_rate(s.q_W_B, s.omega_B, dt).coeffs();
    seg(xn, dist_ukf_idx::rate) = s.omega_B + dt * d.template segment<3>(10);
    seg(xn, dist_ukf_idx::force) = w.f_ext_W;
    seg(xn, dist_ukf_idx::torque) = w.eta_ext_B;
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
    return d;
  }

  Tangent process_noise_diagonal(const State&, const Input&, Scalar dt) const { return q_density * dt; }

  /// out = B C Bᵀ for the conditional covariance C of the linear coordinates, ordered
  /// [p v f η] (the tangent coordinates outside kNonlinearIndices, in increasing order).
  void propagate_linear_covariance(const Mat<Scalar, kLinearDim, kLinearDim>& C, const Input&,
                                   Scalar dt, Covariance& out) const {
    constexpr int cp = 0, cv = 3, cf = 6, ce = 9;  // blocks of C
    const Scalar dtm = dt / body.mass();
    const Mat3<Scalar> G_we = dt * body.inertia_inverse();
    Mat<Scalar, kTangentDim, kLinearDim> G;  // B C, by row blocks of B
    G.template middleRows<3>(dist_idx::pos.start) = C.template middleRows<3>(cp) + dt * C.template middleRows<3>(cv);
    G.template middleRows<3>(dist_idx::vel.start) = C.template middleRows<3>(cv) + dtm * C.template middleRows<3>(cf);
    G.template middleRows<3>(dist_idx::att.start).setZero();
    G.template middleRows<3>(dist_idx::rate.start).noalias() = G_we * C.template middleRows<3>(ce);
    G.template middleRows<3>(dist_idx::force.start) = C.template middleRows<3>(cf);
    G.template middleRows<3>(dist_idx::torque.start) = C.template middleRows<3>(ce);
    // out = G Bᵀ, by column blocks of Bᵀ.
    out.template middleCols<3>(dist_idx::pos.start) = G.template middleCols<3>(cp) + dt * G.template middleCols<3>(cv);
    out.template middleCols<3>(dist_idx::vel.start) = G.template middleCols<3>(cv) + dtm * G.template middleCols<3>(cf);
    out.template middleCols<3>(dist_idx::att.start).setZero();
    out.template middleCols<3>(dist_idx::rate.start).noalias() = G.template middleCols<3>(ce) * G_we.transpose();
    out.template middleCols<3>(dist_idx::force.start) = G.template middleCols<3>(cf);
    out.template middleCols<3>(dist_idx::torque.start) = G.template middleCols<3>(ce);
  }

  Status check_input(const Input& u) const {
    if (!(std::abs(u(0)) <= max_thrust)) return Status::kInvalidArgument;
    for (int i = 1; i < 4; ++i)
      if (!(std::abs(u(i)) <= max_torque)) return Status::kInvalidArgument;
    return Status::kOk;
  }

  /// Keeps the mean in its domain (the quaternion is kept unit by boxplus/transition).
  bool saturate(State& x) const {
    bool c = detail::clip(seg(x, dist_ukf_idx::pos), limits.position);
    c |= detail::clip(seg(x, dist_ukf_idx::vel), limits.velocity);
    c |= detail::clip(seg(x, dist_ukf_idx::rate), limits.rate);
    c |= detail::clip(seg(x, dist_ukf_idx::force), limits.force);
    c |= detail::clip(seg(x, dist_ukf_idx::torque), limits.torque);
    return c;
  }
};

/// The disturbance UKF with its measurement groups (a front end for gust::Ukf). ModelT is
/// DisturbanceUkfModel<Scalar>, whose exact linear-substructure shortcut the UKF uses, or
/// FullUnscentedTransform<DisturbanceUkfModel<Scalar>> for the full 37-point transform.
template <typename Scalar = double, class ModelT = DisturbanceUkfModel<Scalar>>
class DisturbanceUkf
    : public detail::DisturbanceFilterBase<Ukf<ModelT>, dist_ukf_idx::rate.start, dist_ukf_idx::force.start,
                                           dist_ukf_idx::torque.start> {
  using Base = detail::DisturbanceFilterBase<Ukf<ModelT>, dist_ukf_idx::rate.start, dist_ukf_idx::force.start,
                                             dist_ukf_idx::torque.start>;

 public:
  using typename Base::Config;
  using typename Base::Covariance;
  using typename Base::Input;
  using typename Base::Measurement;
  using typename Base::State;
  using Model = ModelT;
  using PositionModel = DirectVectorMeasurement<Scalar, dist_ukf_idx::pos.start, dist_idx::pos.start>;
  using VelocityModel = DirectVectorMeasurement<Scalar, dist_ukf_idx::vel.start, dist_idx::vel.start>;
  using AttitudeModel = QuaternionAttitudeMeasurement<Scalar, dist_ukf_idx::quat.start, dist_idx::att.start>;
  using RateModel = DirectVectorMeasurement<Scalar, dist_ukf_idx::rate.start, dist_idx::rate.start>;
  static constexpr AttitudeForm kAttitudeForm = AttitudeForm::kQuaternion;

  explicit DisturbanceUkf(const Config& cfg = Config())
      : Base(cfg, Model::from_config(cfg), ukf_config(cfg)),
        pos_(Base::template make_group<PositionModel>(cfg.meas_sigma_pos, cfg.gate_pos)),
        vel_(Base::template make_group<VelocityModel>(cfg.meas_sigma_vel, cfg.gate_vel)),
        att_(Base::template make_group<AttitudeModel>(cfg.meas_sigma_att, cfg.gate_att)),
        rate_(Base::template make_group<RateModel>(cfg.meas_sigma_rate, cfg.gate_rate)) {
    pos_.max_abs = cfg.max_position;
    vel_.max_abs = cfg.max_velocity;
    rate_.max_abs = cfg.max_rate;
  }

  static typename Base::Filter::Config ukf_config(const Config& cfg) {
    typename Base::Filter::Config u;
    static_cast<FilterConfig<Scalar, dist_idx::kDim>&>(u) = cfg.filter_config();
    u.alpha = cfg.ukf_alpha;
    u.beta = cfg.ukf_beta;
    u.kappa = cfg.ukf_kappa;
    return u;
  }

  using Base::initialize;
  /// Starts at the measured kinematic state with f̂ = η̂ = 0 (attitude: identity if absent).
  Status initialize(const Measurement& z) noexcept {
    const MeasurementMask m = z.mask;
    const MeasurementMask ab = dist_meas::group_bits(m, dist_meas::kAttitude);
    const Status sa = z.check_attitude(ab);
    if (sa != Status::kOk) return sa;
    const Quat<Scalar> q = ab != 0u ? z.quaternion() : Quat<Scalar>::Identity();
    const Status checks[4] = {pos_.check(z.p_W, dist_meas::group_bits(m, 0)),
                              vel_.check(z.v_W, dist_meas::group_bits(m, 1)), att_.check(q, ab),
                              rate_.check(z.omega_B, dist_meas::group_bits(m, 3))};
    for (const Status s : checks)
      if (s != Status::kOk) return s;
    Vec3<Scalar> p = Vec3<Scalar>::Zero(), v = Vec3<Scalar>::Zero(), w = Vec3<Scalar>::Zero();
    for (int i = 0; i < 3; ++i) {
      if (mask_has(m, i)) p(i) = z.p_W(i);
      if (mask_has(m, 3 + i)) v(i) = z.v_W(i);
      if (mask_has(m, 9 + i)) w(i) = z.omega_B(i);
    }
    const State x = Model::pack(p, v, q.normalized(), w, Vec3<Scalar>::Zero(), Vec3<Scalar>::Zero());
    return Base::initialize(x, this->cfg_.initial_covariance(m));
  }

  /// Fuses the present groups of z; the attitude group is all-or-nothing (a rotation).
  Status update(const Measurement& z) noexcept {
    const MeasurementMask m = z.mask;
    Status s = this->update_group(dist_meas::kPosition, pos_, z.p_W, dist_meas::group_bits(m, 0), m);
    s = worst(s, this->update_group(dist_meas::kVelocity, vel_, z.v_W, dist_meas::group_bits(m, 1), m));
    const MeasurementMask ab = dist_meas::group_bits(m, dist_meas::kAttitude);
    const Status sa = z.check_attitude(ab);
    if (sa != Status::kOk) {
      this->info_[dist_meas::kAttitude] = UpdateInfo<Scalar>{};
      this->info_[dist_meas::kAttitude].status = sa;
      s = worst(s, sa);
    } else if (ab != 0u) {
      s = worst(s, this->update_group(dist_meas::kAttitude, att_, z.quaternion(), ab, m));
    } else {
      this->update_group(dist_meas::kAttitude, att_, Quat<Scalar>::Identity(), 0u, m);
    }
    s = worst(s, this->update_group(dist_meas::kRate, rate_, z.omega_B, dist_meas::group_bits(m, 3), m));
    return this->finish_update(s);
  }

  Status step(const Input& u, Scalar dt, const Measurement& z) noexcept {
    const Status sp = this->predict(u, dt);
    return worst(sp, update(z));
  }

  /// The attitude estimate.
  Quat<Scalar> attitude() const { return Model::attitude(this->state()); }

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
