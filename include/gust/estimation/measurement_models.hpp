// The measurement models of the paper's disturbance filters: each group of the state
// estimator's output (position, velocity, attitude, rates) is a selection of tangent coordinates
// with diagonal R, so the filters run sequential scalar updates with no matrix inverse. The
// attitude is measured as Euler angles (EKF, innovation wrapped per angle) or as a unit
// quaternion (UKF, innovation in the MRP chart).
#pragma once

#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/estimation/disturbance_layout.hpp"
#include "gust/estimation/filter_model.hpp"
#include "gust/geometry/mrp.hpp"
#include "gust/geometry/so3.hpp"

namespace gust {

namespace detail {
template <typename Scalar>
Scalar limit_at(Scalar limit, Eigen::Index) noexcept {
  return limit;
}
template <typename Scalar>
Scalar limit_at(const Vec3<Scalar>& limit, Eigen::Index i) noexcept {
  return limit(i);
}

/// Clips v into [−limit, limit] component-wise (one limit, or one per component); true if
/// anything was clipped.
template <class Derived, class Limit>
bool clip(Eigen::MatrixBase<Derived>&& v, const Limit& limit) noexcept {
  bool clipped = false;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const auto l = limit_at(limit, i);
    if (v(i) > l) {
      v(i) = l;
      clipped = true;
    } else if (v(i) < -l) {
      v(i) = -l;
      clipped = true;
    }
  }
  return clipped;
}

/// What every measurement group of the disturbance filters shares: three tangent coordinates
/// from TangentStart, a diagonal R and a χ² gate (0: off).
template <typename Scalar, int TangentStart>
struct AxisSelection {
  static constexpr int kDim = 3;
  static constexpr std::array<int, 3> kSelection{{TangentStart, TangentStart + 1, TangentStart + 2}};
  Vec3<Scalar> variance = Vec3<Scalar>::Ones();
  Scalar gate = Scalar(0);
  Vec3<Scalar> noise_variance() const { return variance; }
  Scalar gate_threshold() const { return gate; }
};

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
struct DirectVectorMeasurement : detail::AxisSelection<Scalar, TangentStart> {
  using Measurement = Vec3<Scalar>;
  Scalar max_abs = std::numeric_limits<Scalar>::max();

  template <class State>
  Vec3<Scalar> innovation(const State& x, const Vec3<Scalar>& z) const {
    return z - x.template segment<3>(StoredStart);
  }
  Status check(const Vec3<Scalar>& z, MeasurementMask mask) const {
    return detail::check_components(z, mask, max_abs);
  }
};

/// Euler angles measured directly (the EKF's attitude): ν = wrap(z − e) per angle, in (−π, π].
template <typename Scalar, int StoredStart>
struct EulerAttitudeMeasurement : detail::AxisSelection<Scalar, StoredStart> {  // Euclidean: stored = tangent
  using Measurement = Vec3<Scalar>;

  template <class State>
  Vec3<Scalar> innovation(const State& x, const Vec3<Scalar>& z) const {
    const auto e = x.template segment<3>(StoredStart);
    return Vec3<Scalar>(wrap_pi(z(0) - e(0)), wrap_pi(z(1) - e(1)), wrap_pi(z(2) - e(2)));
  }
  Status check(const Vec3<Scalar>& z, MeasurementMask mask) const {
    return detail::check_components(z, mask, kMaxEulerAngle<Scalar>);
  }
};

/// A unit quaternion measured directly (the UKF's attitude): ν = q̃ ⊟ q̂ in the MRP chart
/// (≈ the body-frame rotation vector), a selection of the chart coordinates. R is diagonal in
/// the chart; for small tilts that equals the per-angle Euler variances of the EKF.
template <typename Scalar, int StoredStart, int TangentStart>
struct QuaternionAttitudeMeasurement : detail::AxisSelection<Scalar, TangentStart> {
  using Measurement = Quat<Scalar>;

  template <class State>
  Vec3<Scalar> innovation(const State& x, const Quat<Scalar>& z) const {
    Quat<Scalar> q;
    q.coeffs() = x.template segment<4>(StoredStart);
    return boxminus(normalized(z), q);
  }
  Status check(const Quat<Scalar>& z, MeasurementMask mask) const {
    if ((mask & 0x7u) == 0u) return Status::kOk;
    if ((mask & 0x7u) != 0x7u) return Status::kInvalidArgument;  // a rotation is all or nothing
    if (!gust::all_finite(z.coeffs())) return Status::kNanInput;
    const Scalar n = z.norm();
    if (!(std::abs(n - Scalar(1)) <= Scalar(0.1))) return Status::kInvalidArgument;
    return Status::kOk;
  }
};

}  // namespace gust
