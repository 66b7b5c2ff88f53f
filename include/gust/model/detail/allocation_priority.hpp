// The saturation priority of the mixer's allocation (gust/model/mixer.hpp), on the model
// linearized at the current rotor thrusts: the candidate thrusts are
//   f(T', β, α) = c T' + β r + α y + o
// (c: per unit collective thrust, r: the roll/pitch request, y: the yaw request, o: the
// linearization offset), each rotor within [lo_i, hi_i]. Order: roll/pitch and thrust kept
// with the largest yaw fraction α; else the feasible thrust T' closest to T with yaw back
// as far as it fits; else the largest roll/pitch fraction β for which some T' fits. PX4's
// mixer uses this order (roll/pitch, then thrust, then yaw).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>
#include <utility>

#include "gust/core/types.hpp"

namespace gust {
namespace detail {

template <typename Scalar>
struct AllocationInterval {
  Scalar lo = -std::numeric_limits<Scalar>::infinity();
  Scalar hi = std::numeric_limits<Scalar>::infinity();
  bool empty() const noexcept { return !(lo <= hi); }
};

/// What the priority order kept: the collective thrust T', β and α.
template <typename Scalar>
struct AllocationStep {
  Scalar thrust = Scalar(0);
  Scalar beta = Scalar(1);
  Scalar alpha = Scalar(1);
};

// {t : lo − tol <= p + t q <= hi + tol}.
template <typename Scalar, int N>
AllocationInterval<Scalar> interval(const Vec<Scalar, N>& p, const Vec<Scalar, N>& q, const Vec<Scalar, N>& lo,
                                    const Vec<Scalar, N>& hi, Scalar tol) noexcept {
  AllocationInterval<Scalar> I;
  for (int i = 0; i < N; ++i) {
    if (q(i) == Scalar(0)) {
      if (p(i) < lo(i) - tol || p(i) > hi(i) + tol) {
        I.lo = Scalar(1);
        I.hi = Scalar(0);
        return I;
      }
      continue;
    }
    Scalar t1 = (lo(i) - tol - p(i)) / q(i);
    Scalar t2 = (hi(i) + tol - p(i)) / q(i);
    if (q(i) < Scalar(0)) std::swap(t1, t2);
    I.lo = std::max(I.lo, t1);
    I.hi = std::min(I.hi, t2);
  }
  return I;
}

// Largest α ∈ [0, 1] with lo <= base + α yaw <= hi (0 when none fits).
template <typename Scalar, int N>
Scalar best_alpha(const Vec<Scalar, N>& base, const Vec<Scalar, N>& yaw, const Vec<Scalar, N>& lo,
                  const Vec<Scalar, N>& hi, Scalar tol) noexcept {
  const AllocationInterval<Scalar> I = interval<Scalar, N>(base, yaw, lo, hi, tol);
  if (I.empty() || I.hi < Scalar(0) || I.lo > Scalar(1)) return Scalar(0);
  return std::min(Scalar(1), I.hi);
}

// The priority order of the header comment on the linearized model.
template <typename Scalar, int N>
AllocationStep<Scalar> prioritize(const Vec<Scalar, N>& c, const Vec<Scalar, N>& r, const Vec<Scalar, N>& yaw,
                                  const Vec<Scalar, N>& o, const Vec<Scalar, N>& lo, const Vec<Scalar, N>& hi,
                                  Scalar T, Scalar tol) noexcept {
  AllocationStep<Scalar> s;
  s.thrust = T;
  // 1. Roll/pitch and thrust exact, largest yaw fraction.
  {
    const Vec<Scalar, N> base = c * T + r + o;
    const AllocationInterval<Scalar> I = interval<Scalar, N>(base, yaw, lo, hi, tol);
    if (!I.empty() && I.hi >= Scalar(0) && I.lo <= Scalar(1)) {
      s.alpha = std::min(Scalar(1), I.hi);
      return s;
    }
  }
  // 2. Zero yaw fits for some collective thrust: the closest one, then yaw back.
  {
    const AllocationInterval<Scalar> I = interval<Scalar, N>(r + o, c, lo, hi, tol);
    if (!I.empty()) {
      s.thrust = clamp(T, I.lo, I.hi);
      s.alpha = best_alpha<Scalar, N>(c * s.thrust + r + o, yaw, lo, hi, tol);
      return s;
    }
  }
  // 3. Largest roll/pitch scale β for which a collective thrust fits. For rotor i with
  //    c_i ≠ 0 the thrust must lie in [L_i(β), U_i(β)], affine in β; all pairs L_i <= U_j
  //    give linear bounds on β (rotors with c_i = 0 bound β directly).
  Scalar beta_lo = Scalar(0), beta_hi = Scalar(1);
  std::array<Scalar, N> l0{}, l1{}, u0{}, u1{};
  std::array<bool, N> has{};
  auto bound = [&](Scalar k0, Scalar k1) {  // k0 + k1 β >= 0
    if (k1 < Scalar(0)) beta_hi = std::min(beta_hi, k0 / -k1);
    else if (k1 > Scalar(0)) beta_lo = std::max(beta_lo, -k0 / k1);
    else if (k0 < Scalar(0)) beta_lo = Scalar(2);  // infeasible
  };
  for (int i = 0; i < N; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (c(i) == Scalar(0)) {
      has[k] = false;
      bound(o(i) - (lo(i) - tol), r(i));   // o + β r >= lo
      bound((hi(i) + tol) - o(i), -r(i));  // o + β r <= hi
      continue;
    }
    has[k] = true;
    const Scalar a_lo = (lo(i) - tol - o(i)) / c(i), a_hi = (hi(i) + tol - o(i)) / c(i);
    const Scalar slope = -r(i) / c(i);
    l0[k] = c(i) > Scalar(0) ? a_lo : a_hi;
    u0[k] = c(i) > Scalar(0) ? a_hi : a_lo;
    l1[k] = slope;
    u1[k] = slope;
  }
  for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i)
    for (std::size_t j = 0; j < static_cast<std::size_t>(N); ++j)
      if (has[i] && has[j]) bound(u0[j] - l0[i], u1[j] - l1[i]);
  if (beta_lo <= beta_hi) {
    s.beta = beta_hi;
    const Vec<Scalar, N> base = s.beta * r + o;
    AllocationInterval<Scalar> I = interval<Scalar, N>(base, c, lo, hi, tol);
    if (I.empty()) {  // a single point lost to rounding: take the middle
      const Scalar mid = Scalar(0.5) * (I.lo + I.hi);
      I.lo = I.hi = mid;
    }
    s.thrust = clamp(T, I.lo, I.hi);
    s.alpha = best_alpha<Scalar, N>(c * s.thrust + base, yaw, lo, hi, tol);
    return s;
  }
  // Nothing fits even without roll/pitch (bounds inconsistent with the offset): keep
  // the thrust split and let the caller clip each rotor.
  s.beta = Scalar(0);
  s.alpha = Scalar(0);
  return s;
}

}  // namespace detail
}  // namespace gust
