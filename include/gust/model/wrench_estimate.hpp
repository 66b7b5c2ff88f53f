// The small interface through which a disturbance estimate reaches a controller: a force (world
// frame) and a torque (body frame), each with its covariance, and whether it may be used.
// Controllers take this struct, never a filter type, so any estimator (gust's EKF/UKF, an
// autopilot's own observer, a test's oracle) can feed them.
#pragma once

#include "gust/core/types.hpp"

namespace gust {

template <typename Scalar = double>
struct WrenchEstimate {
  Vec3<Scalar> force_W = Vec3<Scalar>::Zero();        ///< f̂_ext, world frame [N]
  Mat3<Scalar> force_cov = Mat3<Scalar>::Zero();      ///< its covariance [N²]
  Vec3<Scalar> torque_B = Vec3<Scalar>::Zero();       ///< η̂_ext, body frame [N·m]
  Mat3<Scalar> torque_cov = Mat3<Scalar>::Zero();     ///< its covariance [(N·m)²]
  bool valid = false;  ///< false until the estimator is initialised and healthy
};

}  // namespace gust
