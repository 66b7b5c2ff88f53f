// The paper's force/torque disturbance UKF (§III-B) with its measurement groups: position,
// velocity, the attitude as a unit quaternion (Euler input is converted; the innovation
// q̃ ⊟ q̂ lives in the MRP chart) and rates, each a selection of the tangent with diagonal R,
// so the update is the EKF's sequential one (exact for a selection). The process model is
// DisturbanceUkfModel (disturbance_ukf_model.hpp); ModelT may be
// FullUnscentedTransform<DisturbanceUkfModel<…>> to run the full transform instead of the
// exact shortcut. The shared front-end logic is in detail/disturbance_filter_base.hpp.
#pragma once

#include "gust/estimation/detail/disturbance_filter_base.hpp"
#include "gust/estimation/disturbance_config.hpp"
#include "gust/estimation/disturbance_layout.hpp"
#include "gust/estimation/disturbance_ukf_model.hpp"
#include "gust/estimation/measurement_models.hpp"
#include "gust/estimation/ukf.hpp"

namespace gust {

namespace detail {
template <typename Scalar, class ModelT>
struct DisturbanceUkfTraits {
  using Model = ModelT;
  using State = typename Model::State;
  using PositionModel = DirectVectorMeasurement<Scalar, dist_ukf_idx::pos.start, dist_idx::pos.start>;
  using VelocityModel = DirectVectorMeasurement<Scalar, dist_ukf_idx::vel.start, dist_idx::vel.start>;
  using AttitudeModel = QuaternionAttitudeMeasurement<Scalar, dist_ukf_idx::quat.start, dist_idx::att.start>;
  using RateModel = DirectVectorMeasurement<Scalar, dist_ukf_idx::rate.start, dist_idx::rate.start>;
  static constexpr AttitudeForm kAttitudeForm = AttitudeForm::kQuaternion;
  static constexpr int kRateStored = dist_ukf_idx::rate.start;
  static constexpr int kForceStored = dist_ukf_idx::force.start;
  static constexpr int kTorqueStored = dist_ukf_idx::torque.start;
  static constexpr int kBiasStored = dist_ukf_idx::bias.start;

  static UkfConfig<Scalar, Model::kTangentDim> filter_config(const DisturbanceFilterConfig<Scalar>& cfg) {
    UkfConfig<Scalar, Model::kTangentDim> u;
    static_cast<FilterConfig<Scalar, Model::kTangentDim>&>(u) = cfg.template filter_config<Model::kTangentDim>();
    u.alpha = cfg.ukf_alpha;
    u.beta = cfg.ukf_beta;
    u.kappa = cfg.ukf_kappa;
    return u;
  }
  static Quat<Scalar> attitude_of(const VehicleMeasurement<Scalar>& z) { return z.quaternion(); }
  static Quat<Scalar> identity_attitude() { return Quat<Scalar>::Identity(); }
  static State initial_state(const VehicleMeasurement<Scalar>& z, const Quat<Scalar>& q) {
    Vec3<Scalar> p = Vec3<Scalar>::Zero(), v = Vec3<Scalar>::Zero(), w = Vec3<Scalar>::Zero();
    for (int i = 0; i < 3; ++i) {
      if (mask_has(z.mask, 3 * dist_meas::kPosition + i)) p(i) = z.p_W(i);
      if (mask_has(z.mask, 3 * dist_meas::kVelocity + i)) v(i) = z.v_W(i);
      if (mask_has(z.mask, 3 * dist_meas::kRate + i)) w(i) = z.omega_B(i);
    }
    return Model::pack(p, v, normalized(q), w, Vec3<Scalar>::Zero(), Vec3<Scalar>::Zero());
  }
};
}  // namespace detail

template <typename Scalar = double, bool GyroBias = false, class ModelT = DisturbanceUkfModel<Scalar, GyroBias>>
class DisturbanceUkf
    : public detail::DisturbanceFilterBase<Ukf<ModelT>, detail::DisturbanceUkfTraits<Scalar, ModelT>> {
  using Base = detail::DisturbanceFilterBase<Ukf<ModelT>, detail::DisturbanceUkfTraits<Scalar, ModelT>>;

 public:
  using Base::Base;
  /// The attitude estimate.
  Quat<Scalar> attitude() const { return ModelT::attitude(this->state()); }
};

}  // namespace gust
