// The paper's force/torque disturbance EKF (§III-A) with its measurement groups: position,
// velocity, Euler attitude (innovations wrapped per angle) and rates, each a selection of the
// state with diagonal R, so the update is a run of sequential scalar updates with no matrix
// inverse. The process model is DisturbanceEkfModel (disturbance_ekf_model.hpp); with
// GyroBias = true the state carries the gyro bias b_g, for state estimators whose rates are
// biased (GPS/INS grade). The shared front-end logic is in detail/disturbance_filter_base.hpp.
#pragma once

#include "gust/estimation/detail/disturbance_filter_base.hpp"
#include "gust/estimation/disturbance_config.hpp"
#include "gust/estimation/disturbance_ekf_model.hpp"
#include "gust/estimation/disturbance_layout.hpp"
#include "gust/estimation/ekf.hpp"
#include "gust/estimation/measurement_models.hpp"

namespace gust {

namespace detail {
template <typename Scalar, bool GyroBias>
struct DisturbanceEkfTraits {
  using Model = DisturbanceEkfModel<Scalar, GyroBias>;
  using State = typename Model::State;
  using PositionModel = DirectVectorMeasurement<Scalar, dist_idx::pos.start, dist_idx::pos.start>;
  using VelocityModel = DirectVectorMeasurement<Scalar, dist_idx::vel.start, dist_idx::vel.start>;
  using AttitudeModel = EulerAttitudeMeasurement<Scalar, dist_idx::att.start>;
  using RateModel = DirectVectorMeasurement<Scalar, dist_idx::rate.start, dist_idx::rate.start>;
  static constexpr AttitudeForm kAttitudeForm = AttitudeForm::kEuler;
  static constexpr int kRateStored = dist_idx::rate.start;
  static constexpr int kForceStored = dist_idx::force.start;
  static constexpr int kTorqueStored = dist_idx::torque.start;
  static constexpr int kBiasStored = dist_idx::bias.start;

  static FilterConfig<Scalar, Model::kStateDim> filter_config(const DisturbanceFilterConfig<Scalar>& cfg) {
    return cfg.template filter_config<Model::kStateDim>();
  }
  static Vec3<Scalar> attitude_of(const VehicleMeasurement<Scalar>& z) { return z.euler(); }
  static Vec3<Scalar> identity_attitude() { return Vec3<Scalar>::Zero(); }
  static State initial_state(const VehicleMeasurement<Scalar>& z, const Vec3<Scalar>& e) {
    State x = State::Zero();
    const Vec3<Scalar>* src[4] = {&z.p_W, &z.v_W, &e, &z.omega_B};
    for (int g = 0; g < 4; ++g)
      for (int i = 0; i < 3; ++i)
        if (mask_has(z.mask, 3 * g + i)) x(3 * g + i) = (*src[g])(i);
    return x;
  }
};
}  // namespace detail

template <typename Scalar = double, bool GyroBias = false>
class DisturbanceEkf : public detail::DisturbanceFilterBase<Ekf<DisturbanceEkfModel<Scalar, GyroBias>>,
                                                            detail::DisturbanceEkfTraits<Scalar, GyroBias>> {
  using Base = detail::DisturbanceFilterBase<Ekf<DisturbanceEkfModel<Scalar, GyroBias>>,
                                             detail::DisturbanceEkfTraits<Scalar, GyroBias>>;

 public:
  using Base::Base;
};

}  // namespace gust
