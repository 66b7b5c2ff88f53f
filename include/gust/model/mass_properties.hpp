// The one check of a rigid body's mass properties, shared by VehicleParams and RigidBody:
// a mass in (0, 1e4] kg, and an inertia tensor that is bounded, symmetric, positive definite and
// physically realisable (its principal moments satisfy the triangle inequality
// J_1 + J_2 ≥ J_3, which every mass distribution does).
#pragma once

#include <cmath>

#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/numerics/covariance.hpp"
#include "gust/numerics/small_linalg.hpp"

namespace gust {

template <typename Scalar>
void validate_mass_properties(Validation& v, Scalar mass, const Mat3<Scalar>& inertia) {
  // Upper bounds far beyond any multirotor (a typo of 1e300 must not validate): 10 t, 1e4 kg·m².
  v.positive("mass", static_cast<double>(mass)).in_range("mass", static_cast<double>(mass), 1e-4, 1e4);
  v.all_finite("inertia", inertia).all_in_range("inertia", inertia, -1e4, 1e4);
  if (!v) return;
  const Scalar scale = inertia.cwiseAbs().maxCoeff();
  v.require((inertia - inertia.transpose()).cwiseAbs().maxCoeff() <= Scalar(1e-9) * scale, "inertia",
            "must be symmetric");
  if (!v) return;
  Mat3<Scalar> L = inertia;
  v.require(scale > Scalar(0) && cholesky_in_place(L), "inertia", "must be positive definite");
  if (!v) return;
  const Vec3<Scalar> l = symmetric_eigenvalues(inertia);  // ascending
  if (!(l(0) + l(1) >= l(2) * (Scalar(1) - Scalar(1e-6))))
    v.fail("inertia") << "must satisfy the triangle inequality of a rigid body (principal moments " << l(0)
                      << ", " << l(1) << ", " << l(2) << ")";
}

}  // namespace gust
