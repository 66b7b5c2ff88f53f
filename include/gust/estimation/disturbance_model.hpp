// What the paper's two disturbance filters (§III-A EKF, §III-B UKF) share: the state layout
// x = [p v att ω_B f_ext η_ext_B] (the EKF's state, and the UKF's tangent space), the input
// u = [T̂ η̂_prop], the measurement z = [p̃ ṽ att̃ ω̃] as delivered by the onboard state
// estimator, the tuning (process-noise densities of the random-walk disturbances, measurement
// noise per group, initial covariance, gates, accepted domains) and the measurement models.
// Process noise is specified as continuous-time densities, Q = diag(σ²)·dt, so the tuning does
// not change with the (variable) filter rate.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/core/index.hpp"
#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/estimation/filter_model.hpp"
#include "gust/geometry/euler.hpp"
#include "gust/geometry/mrp.hpp"
#include "gust/geometry/so3.hpp"
#include "gust/model/rigid_body.hpp"
#include "gust/model/wrench_estimate.hpp"

namespace gust {

/// Layout of the 18-dim disturbance state (the EKF's state; the UKF's tangent space, whose
/// attitude block is the MRP chart vector of gust/geometry/mrp.hpp).
namespace dist_idx {
inline constexpr Slice<0, 3> pos{};     ///< p_W [m]
inline constexpr Slice<3, 3> vel{};     ///< v_W [m/s]
inline constexpr Slice<6, 3> att{};     ///< EKF: [φ θ ψ] [rad]; UKF tangent: chart δ [rad]
inline constexpr Slice<9, 3> rate{};    ///< ω_B [rad/s]
inline constexpr Slice<12, 3> force{};  ///< f_ext, world frame [N]
inline constexpr Slice<15, 3> torque{}; ///< η_ext, body frame [N·m]
inline constexpr int kDim = 18;
static_assert(tiles<kDim>(pos, vel, att, rate, force, torque), "disturbance layout must tile");
static_assert(pos.start == rb_idx::pos.start && vel.start == rb_idx::vel.start &&
                  att.start == rb_idx::att.start && rate.start == rb_idx::rate.start,
              "the rigid-body part must match RigidBody's Euler-form layout");
}  // namespace dist_idx

/// Stored layout of the UKF state: the attitude as a unit quaternion (x, y, z, w).
namespace dist_ukf_idx {
inline constexpr Slice<0, 3> pos{};
inline constexpr Slice<3, 3> vel{};
inline constexpr Slice<6, 4> quat{};
inline constexpr Slice<10, 3> rate{};
inline constexpr Slice<13, 3> force{};
inline constexpr Slice<16, 3> torque{};
inline constexpr int kDim = 19;
static_assert(tiles<kDim>(pos, vel, quat, rate, force, torque), "UKF stored layout must tile");
}  // namespace dist_ukf_idx

/// Input u = [T̂, η̂_prop,B] from the rotor maps and the mixer.
namespace dist_input_idx {
inline constexpr Slice<0, 1> thrust{};  ///< collective thrust along +z_B [N]
inline constexpr Slice<1, 3> torque{};  ///< propeller torque, body frame [N·m]
inline constexpr int kDim = 4;
static_assert(tiles<kDim>(thrust, torque), "input layout must tile");
}  // namespace dist_input_idx

template <typename Scalar>
using DisturbanceInput = Vec<Scalar, dist_input_idx::kDim>;

template <typename Scalar>
DisturbanceInput<Scalar> make_disturbance_input(Scalar thrust, const Vec3<Scalar>& eta_prop_B) {
  DisturbanceInput<Scalar> u;
  u << thrust, eta_prop_B;
  return u;
}

/// Measurement groups and their bits in VehicleMeasurement::mask (bit = component of z).
namespace dist_meas {
inline constexpr int kPosition = 0, kVelocity = 1, kAttitude = 2, kRate = 3, kGroups = 4;
inline constexpr MeasurementMask kPositionBits = 0x007u;
inline constexpr MeasurementMask kVelocityBits = 0x038u;
inline constexpr MeasurementMask kAttitudeBits = 0x1C0u;
inline constexpr MeasurementMask kRateBits = 0xE00u;
inline constexpr MeasurementMask kAll = 0xFFFu;
/// The 3 bits of group g, shifted down to bits 0..2.
constexpr MeasurementMask group_bits(MeasurementMask mask, int g) noexcept {
  return (mask >> (3 * g)) & 0x7u;
}
}  // namespace dist_meas

/// Largest accepted magnitude of a measured Euler angle [rad]: any angle is wrapped, but beyond
/// this the wrap loses precision and the value is certainly not an attitude.
template <typename Scalar>
inline constexpr Scalar kMaxEulerAngle = Scalar(1e4);

enum class AttitudeForm : std::uint8_t { kEuler, kQuaternion };

/// The state estimator's output at one instant: z = [p̃ ṽ att̃ ω̃]. Components whose mask bit
/// (dist_meas) is clear are absent and may hold anything.
template <typename Scalar = double>
struct VehicleMeasurement {
  Vec3<Scalar> p_W = Vec3<Scalar>::Zero();
  Vec3<Scalar> v_W = Vec3<Scalar>::Zero();
  AttitudeForm attitude_form = AttitudeForm::kEuler;
  Vec3<Scalar> rpy = Vec3<Scalar>::Zero();          ///< ZYX Euler [φ θ ψ] (kEuler)
  Quat<Scalar> q_W_B = Quat<Scalar>::Identity();    ///< body → world (kQuaternion)
  Vec3<Scalar> omega_B = Vec3<Scalar>::Zero();
  MeasurementMask mask = dist_meas::kAll;

  static VehicleMeasurement from_euler(const Vec3<Scalar>& p, const Vec3<Scalar>& v,
                                       const Vec3<Scalar>& rpy_in, const Vec3<Scalar>& omega) {
    VehicleMeasurement m;
    m.p_W = p;
    m.v_W = v;
    m.attitude_form = AttitudeForm::kEuler;
    m.rpy = rpy_in;
    m.omega_B = omega;
    return m;
  }
  static VehicleMeasurement from_quaternion(const Vec3<Scalar>& p, const Vec3<Scalar>& v,
                                            const Quat<Scalar>& q, const Vec3<Scalar>& omega) {
    VehicleMeasurement m;
    m.p_W = p;
    m.v_W = v;
    m.attitude_form = AttitudeForm::kQuaternion;
    m.q_W_B = q;
    m.omega_B = omega;
    return m;
  }
  /// kOk, or why the attitude components selected by `bits` (3 bits) cannot be used: NaN/Inf
  /// (kNanInput) or Euler angles beyond kMaxEulerAngle (kInvalidArgument).
  Status check_attitude(MeasurementMask bits) const {
    if (bits == 0u) return Status::kOk;
    if (attitude_form == AttitudeForm::kQuaternion)
      return q_W_B.coeffs().allFinite() ? Status::kOk : Status::kNanInput;
    for (int i = 0; i < 3; ++i) {
      if (!mask_has(bits, i)) continue;
      if (!std::isfinite(rpy(i))) return Status::kNanInput;
      if (!(std::abs(rpy(i)) <= kMaxEulerAngle<Scalar>)) return Status::kInvalidArgument;
    }
    return Status::kOk;
  }
  /// The attitude as Euler angles (converted if given as a quaternion).
  Vec3<Scalar> euler() const {
    return attitude_form == AttitudeForm::kEuler ? rpy : euler_from_quaternion(q_W_B);
  }
  /// The attitude as a quaternion (converted if given as Euler angles; as given otherwise, so
  /// that a filter can reject a non-unit one).
  Quat<Scalar> quaternion() const {
    return attitude_form == AttitudeForm::kQuaternion ? q_W_B : quaternion_from_euler(rpy);
  }
};

/// Tuning and limits of the disturbance filters (EKF and UKF use the same values, as in the
/// paper: "the same variance settings").
template <typename Scalar = double>
struct DisturbanceFilterConfig {
  typename RigidBody<Scalar>::Params body{};  ///< mass and inertia of the vehicle

  // Process-noise densities, Q = diag(σ²)·dt. σ_force and σ_torque are the random-walk
  // tuning knobs of the paper (faster convergence vs noisier estimates).
  Scalar sigma_force = Scalar(0.2);    ///< [N/√s]
  Scalar sigma_torque = Scalar(0.02);  ///< [N·m/√s]
  Scalar sigma_pos = Scalar(1e-3);     ///< [m/√s]
  Scalar sigma_vel = Scalar(0.05);     ///< [m/s/√s]  (thrust-map error)
  Scalar sigma_att = Scalar(1e-3);     ///< [rad/√s]
  Scalar sigma_rate = Scalar(0.05);    ///< [rad/s/√s] (torque-map error)

  // Measurement noise, standard deviation per axis (R = diag(σ²)).
  Vec3<Scalar> meas_sigma_pos = Vec3<Scalar>::Constant(Scalar(0.002));   ///< [m]
  Vec3<Scalar> meas_sigma_vel = Vec3<Scalar>::Constant(Scalar(0.02));    ///< [m/s]
  Vec3<Scalar> meas_sigma_att = Vec3<Scalar>::Constant(Scalar(0.005));   ///< [rad]
  Vec3<Scalar> meas_sigma_rate = Vec3<Scalar>::Constant(Scalar(0.01));   ///< [rad/s]

  // Initial covariance: measured kinematic states start at their measurement variance.
  Scalar init_sigma_force = Scalar(2);       ///< [N]
  Scalar init_sigma_torque = Scalar(0.1);    ///< [N·m]
  Scalar init_sigma_unmeasured = Scalar(10);  ///< σ of kinematic states absent at initialisation

  // Mahalanobis gates (χ² thresholds on each group's NIS, 3 dof; ≤ 0: off) and recovery.
  Scalar gate_pos = Scalar(0);
  Scalar gate_vel = Scalar(0);
  Scalar gate_att = Scalar(0);
  Scalar gate_rate = Scalar(0);
  /// After this many consecutive gated updates of a group its states are re-initialised from
  /// the measurement (0: never).
  int gate_reset_count = 20;

  // Accepted domain. Inputs and measurements outside it are rejected with kInvalidArgument
  // (kInvalidDt for dt); the state is kept inside it (clipped, reported as kSaturated), which
  // also stops forward Euler from running away on Euler's equations at absurd rates.
  Scalar max_dt = Scalar(0.5);          ///< [s]
  Scalar max_thrust = Scalar(1e3);      ///< |T| [N]
  Scalar max_torque = Scalar(1e2);      ///< |η_prop,i| [N·m]
  Scalar max_position = Scalar(1e6);    ///< |p_i| [m]
  Scalar max_velocity = Scalar(1e3);    ///< |v_i| [m/s]
  Scalar max_rate = Scalar(100);        ///< |ω_i| [rad/s]
  Scalar max_force = Scalar(1e3);       ///< |f_ext,i| of the estimate [N]
  Scalar max_ext_torque = Scalar(1e2);  ///< |η_ext,i| of the estimate [N·m]

  // Covariance health: variance caps after prediction (σ_max²) and floors after update.
  Scalar cap_force = Scalar(1e4);    ///< [N²]
  Scalar cap_torque = Scalar(1e2);   ///< [(N·m)²]
  Scalar cap_pos = Scalar(1e8);      ///< [m²]
  Scalar cap_vel = Scalar(1e6);      ///< [(m/s)²]
  Scalar cap_att = Scalar(25);       ///< [rad²]
  Scalar cap_rate = Scalar(1e4);     ///< [(rad/s)²]
  Scalar variance_floor = Scalar(1e-12);  ///< all states
  /// Where positive definiteness is verified by a Cholesky factorisation: kAfterUpdate (the
  /// default) checks once per step, after all groups of update(z); kAfterPredict after each
  /// prediction; kAlways both. A covariance found not PD is repaired (kNotPositiveDefinite).
  PdCheck pd_check = PdCheck::kAfterUpdate;

  // Unscented transform of the UKF (see gust/estimation/ukf.hpp).
  Scalar ukf_alpha = Scalar(1);
  Scalar ukf_beta = Scalar(2);
  Scalar ukf_kappa = Scalar(0);

  Validation validate() const {
    Validation v("disturbance_filter");
    v.merge(body.validate());
    v.positive("sigma_force", static_cast<double>(sigma_force));
    v.positive("sigma_torque", static_cast<double>(sigma_torque));
    v.positive("sigma_pos", static_cast<double>(sigma_pos));
    v.positive("sigma_vel", static_cast<double>(sigma_vel));
    v.positive("sigma_att", static_cast<double>(sigma_att));
    v.positive("sigma_rate", static_cast<double>(sigma_rate));
    v.all_positive("meas_sigma_pos", meas_sigma_pos);
    v.all_positive("meas_sigma_vel", meas_sigma_vel);
    v.all_positive("meas_sigma_att", meas_sigma_att);
    v.all_positive("meas_sigma_rate", meas_sigma_rate);
    v.positive("init_sigma_force", static_cast<double>(init_sigma_force));
    v.positive("init_sigma_torque", static_cast<double>(init_sigma_torque));
    v.positive("init_sigma_unmeasured", static_cast<double>(init_sigma_unmeasured));
    v.require(std::isfinite(static_cast<double>(gate_pos)), "gate_pos", "must be finite");
    v.require(std::isfinite(static_cast<double>(gate_vel)), "gate_vel", "must be finite");
    v.require(std::isfinite(static_cast<double>(gate_att)), "gate_att", "must be finite");
    v.require(std::isfinite(static_cast<double>(gate_rate)), "gate_rate", "must be finite");
    v.require(gate_reset_count >= 0, "gate_reset_count", "must be >= 0");
    v.positive("max_dt", static_cast<double>(max_dt));
    v.positive("max_thrust", static_cast<double>(max_thrust));
    v.positive("max_torque", static_cast<double>(max_torque));
    v.positive("max_position", static_cast<double>(max_position));
    v.positive("max_velocity", static_cast<double>(max_velocity));
    v.positive("max_rate", static_cast<double>(max_rate));
    v.positive("max_force", static_cast<double>(max_force));
    v.positive("max_ext_torque", static_cast<double>(max_ext_torque));
    v.positive("cap_force", static_cast<double>(cap_force));
    v.positive("cap_torque", static_cast<double>(cap_torque));
    v.positive("cap_pos", static_cast<double>(cap_pos));
    v.positive("cap_vel", static_cast<double>(cap_vel));
    v.positive("cap_att", static_cast<double>(cap_att));
    v.positive("cap_rate", static_cast<double>(cap_rate));
    v.positive("variance_floor", static_cast<double>(variance_floor));
    const Scalar min_cap = std::min({cap_force, cap_torque, cap_pos, cap_vel, cap_att, cap_rate});
    v.require(variance_floor < min_cap, "variance_floor", "must be below every variance cap");
    return v;
  }

  /// Process-noise densities σ² per state (Q = q · dt).
  Vec<Scalar, dist_idx::kDim> process_noise_density() const {
    Vec<Scalar, dist_idx::kDim> q;
    seg(q, dist_idx::pos).setConstant(sigma_pos * sigma_pos);
    seg(q, dist_idx::vel).setConstant(sigma_vel * sigma_vel);
    seg(q, dist_idx::att).setConstant(sigma_att * sigma_att);
    seg(q, dist_idx::rate).setConstant(sigma_rate * sigma_rate);
    seg(q, dist_idx::force).setConstant(sigma_force * sigma_force);
    seg(q, dist_idx::torque).setConstant(sigma_torque * sigma_torque);
    return q;
  }
  Vec<Scalar, dist_idx::kDim> variance_caps() const {
    Vec<Scalar, dist_idx::kDim> c;
    seg(c, dist_idx::pos).setConstant(cap_pos);
    seg(c, dist_idx::vel).setConstant(cap_vel);
    seg(c, dist_idx::att).setConstant(cap_att);
    seg(c, dist_idx::rate).setConstant(cap_rate);
    seg(c, dist_idx::force).setConstant(cap_force);
    seg(c, dist_idx::torque).setConstant(cap_torque);
    return c;
  }
  FilterConfig<Scalar, dist_idx::kDim> filter_config() const {
    FilterConfig<Scalar, dist_idx::kDim> f;
    f.max_dt = max_dt;
    f.variance_floor.setConstant(variance_floor);
    f.variance_cap = variance_caps();
    // kAfterUpdate is done by the disturbance filters once per step, not per group.
    f.pd_check = checks_after_predict(pd_check) ? PdCheck::kAfterPredict : PdCheck::kNever;
    return f;
  }
  /// Initial covariance for a start from measurement m (absent groups get init_sigma_unmeasured).
  Mat<Scalar, dist_idx::kDim, dist_idx::kDim> initial_covariance(MeasurementMask mask) const {
    Vec<Scalar, dist_idx::kDim> d;
    const Vec3<Scalar>* sig[4] = {&meas_sigma_pos, &meas_sigma_vel, &meas_sigma_att, &meas_sigma_rate};
    for (int g = 0; g < 4; ++g)
      for (int i = 0; i < 3; ++i)
        d(3 * g + i) = mask_has(mask, 3 * g + i) ? (*sig[g])(i) * (*sig[g])(i)
                                                 : init_sigma_unmeasured * init_sigma_unmeasured;
    seg(d, dist_idx::force).setConstant(init_sigma_force * init_sigma_force);
    seg(d, dist_idx::torque).setConstant(init_sigma_torque * init_sigma_torque);
    return d.asDiagonal();
  }
};

/// The state domain of the disturbance models (see DisturbanceFilterConfig).
template <typename Scalar>
struct DisturbanceStateLimits {
  Scalar position = Scalar(1e6), velocity = Scalar(1e3), rate = Scalar(100), force = Scalar(1e3),
         torque = Scalar(1e2);
  static DisturbanceStateLimits from_config(const DisturbanceFilterConfig<Scalar>& c) {
    return {c.max_position, c.max_velocity, c.max_rate, c.max_force, c.max_ext_torque};
  }
};

namespace detail {
/// Clips v into [−limit, limit] component-wise; true if anything was clipped.
template <class Derived, typename Scalar>
bool clip(Eigen::MatrixBase<Derived>&& v, Scalar limit) noexcept {
  bool clipped = false;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (v(i) > limit) {
      v(i) = limit;
      clipped = true;
    } else if (v(i) < -limit) {
      v(i) = -limit;
      clipped = true;
    }
  }
  return clipped;
}

template <typename Scalar>
Status check_components(const Vec3<Scalar>& z, MeasurementMask mask, Scalar max_abs) noexcept {
  for (int i = 0; i < 3; ++i) {
    if (!mask_has(mask, i)) continue;
    if (!std::isfinite(z(i))) return Status::kNanInput;
    if (!(std::abs(z(i)) <= max_abs)) return Status::kInvalidArgument;
  }
  return Status::kOk;
}
}  // namespace detail

/// A 3-vector part of the state measured directly (p, v or ω): h(x) = x[StoredStart, +3),
/// a selection of tangent coordinates [TangentStart, +3) with diagonal R.
template <typename Scalar, int StoredStart, int TangentStart>
struct DirectVectorMeasurement {
  static constexpr int kDim = 3;
  using Measurement = Vec3<Scalar>;
  static constexpr std::array<int, 3> kSelection{{TangentStart, TangentStart + 1, TangentStart + 2}};
  Vec3<Scalar> variance = Vec3<Scalar>::Ones();
  Scalar gate = Scalar(0);
  Scalar max_abs = std::numeric_limits<Scalar>::max();

  template <class State>
  Vec3<Scalar> innovation(const State& x, const Vec3<Scalar>& z) const {
    return z - x.template segment<3>(StoredStart);
  }
  Vec3<Scalar> noise_variance() const { return variance; }
  Scalar gate_threshold() const { return gate; }
  Status check(const Vec3<Scalar>& z, MeasurementMask mask) const {
    return detail::check_components(z, mask, max_abs);
  }
};

/// Euler angles measured directly (the EKF's attitude): ν = wrap(z − e) per angle, in (−π, π].
template <typename Scalar, int StoredStart>
struct EulerAttitudeMeasurement {
  static constexpr int kDim = 3;
  using Measurement = Vec3<Scalar>;
  // A Euclidean state: stored and tangent coordinates coincide.
  static constexpr std::array<int, 3> kSelection{{StoredStart, StoredStart + 1, StoredStart + 2}};
  Vec3<Scalar> variance = Vec3<Scalar>::Ones();
  Scalar gate = Scalar(0);

  template <class State>
  Vec3<Scalar> innovation(const State& x, const Vec3<Scalar>& z) const {
    const auto e = x.template segment<3>(StoredStart);
    return Vec3<Scalar>(wrap_pi(z(0) - e(0)), wrap_pi(z(1) - e(1)), wrap_pi(z(2) - e(2)));
  }
  Vec3<Scalar> noise_variance() const { return variance; }
  Scalar gate_threshold() const { return gate; }
  Status check(const Vec3<Scalar>& z, MeasurementMask mask) const {
    return detail::check_components(z, mask, kMaxEulerAngle<Scalar>);
  }
};

/// A unit quaternion measured directly (the UKF's attitude): ν = q̃ ⊟ q̂ in the MRP chart
/// (≈ the body-frame rotation vector), a selection of the chart coordinates. R is diagonal in
/// the chart; for small tilts that equals the per-angle Euler variances of the EKF.
template <typename Scalar, int StoredStart, int TangentStart>
struct QuaternionAttitudeMeasurement {
  static constexpr int kDim = 3;
  using Measurement = Quat<Scalar>;
  static constexpr std::array<int, 3> kSelection{{TangentStart, TangentStart + 1, TangentStart + 2}};
  Vec3<Scalar> variance = Vec3<Scalar>::Ones();
  Scalar gate = Scalar(0);

  template <class State>
  Vec3<Scalar> innovation(const State& x, const Quat<Scalar>& z) const {
    Quat<Scalar> q;
    q.coeffs() = x.template segment<4>(StoredStart);
    return boxminus(z.normalized(), q);
  }
  Vec3<Scalar> noise_variance() const { return variance; }
  Scalar gate_threshold() const { return gate; }
  Status check(const Quat<Scalar>& z, MeasurementMask mask) const {
    if ((mask & 0x7u) == 0u) return Status::kOk;
    if ((mask & 0x7u) != 0x7u) return Status::kInvalidArgument;  // a rotation is all or nothing
    if (!z.coeffs().allFinite()) return Status::kNanInput;
    const Scalar n = z.norm();
    if (!(std::abs(n - Scalar(1)) <= Scalar(0.1))) return Status::kInvalidArgument;
    return Status::kOk;
  }
};

}  // namespace gust
