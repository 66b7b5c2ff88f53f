// The OCP-structured QP (the "problem data, in" part of the solver split, HPIPM form):
//
//   min  sum_k  1/2 x'Q x + u'S x + 1/2 u'R u + q'x + r'u
//             + sum over soft rows of 1/2 Z_lb s_lb^2 + z_lb s_lb + 1/2 Z_ub s_ub^2 + z_ub s_ub
//   s.t. x_0 = x0_hat                               (a parameter of solve(), not a variable)
//        x_{k+1} = A x_k + B u_k + b                k = 0..N-1
//        x_lb <= x_k <= x_ub                        k = 1..N   (the bounds of stage 0 are unused)
//        u_lb <= u_k <= u_ub                        k = 0..N-1
//        g_lb - s_lb <= C x_k + D u_k <= g_ub + s_ub,  s_lb, s_ub >= 0   k = 0..N (D unused at N)
//
// Bounds may be +-infinity (that side is absent). A general row is hard unless `soft[j]` is set;
// then both of its sides get a slack with the per-side penalty weights Z (quadratic) and z
// (linear, "exact penalty": a z larger than the row's hard multiplier recovers the hard
// constraint whenever it is feasible). Stage N has no input: only Q, q, x bounds and C, g rows
// are read there. Multiplier conventions are in solution.hpp.
#pragma once

#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/mpc/qp/dims.hpp"

namespace gust::mpc {

template <typename Scalar, int NX, int NU, int NG>
struct QpStage {
  static constexpr Scalar kInf = std::numeric_limits<Scalar>::infinity();

  // Cost.
  Mat<Scalar, NX, NX> Q = Mat<Scalar, NX, NX>::Zero();
  Mat<Scalar, NU, NX> S = Mat<Scalar, NU, NX>::Zero();
  Mat<Scalar, NU, NU> R = Mat<Scalar, NU, NU>::Zero();
  Vec<Scalar, NX> q = Vec<Scalar, NX>::Zero();
  Vec<Scalar, NU> r = Vec<Scalar, NU>::Zero();
  // Dynamics to the next stage (unused at k = N).
  Mat<Scalar, NX, NX> A = Mat<Scalar, NX, NX>::Identity();
  Mat<Scalar, NX, NU> B = Mat<Scalar, NX, NU>::Zero();
  Vec<Scalar, NX> b = Vec<Scalar, NX>::Zero();
  // Box bounds.
  Vec<Scalar, NX> x_lb = Vec<Scalar, NX>::Constant(-kInf);
  Vec<Scalar, NX> x_ub = Vec<Scalar, NX>::Constant(kInf);
  Vec<Scalar, NU> u_lb = Vec<Scalar, NU>::Constant(-kInf);
  Vec<Scalar, NU> u_ub = Vec<Scalar, NU>::Constant(kInf);
  // General rows g_lb <= C x + D u <= g_ub, optionally soft.
  Mat<Scalar, NG, NX> C = Mat<Scalar, NG, NX>::Zero();
  Mat<Scalar, NG, NU> D = Mat<Scalar, NG, NU>::Zero();
  Vec<Scalar, NG> g_lb = Vec<Scalar, NG>::Constant(-kInf);
  Vec<Scalar, NG> g_ub = Vec<Scalar, NG>::Constant(kInf);
  std::array<bool, NG> soft{};
  Vec<Scalar, NG> Z_lb = Vec<Scalar, NG>::Zero();
  Vec<Scalar, NG> Z_ub = Vec<Scalar, NG>::Zero();
  Vec<Scalar, NG> z_lb = Vec<Scalar, NG>::Zero();
  Vec<Scalar, NG> z_ub = Vec<Scalar, NG>::Zero();
};

/// Stage data for k = 0..N, allocated once at construction.
template <typename Scalar, int NX_, int NU_, int NG_>
class OcpQp {
 public:
  static constexpr int NX = NX_;
  static constexpr int NU = NU_;
  static constexpr int NG = NG_;
  using Dims = QpDims<NX, NU, NG>;
  using Stage = QpStage<Scalar, NX, NU, NG>;

  /// Never throws: from invalid dims the problem has one stage pair (N = 1), configured() is
  /// false and the solver rejects it with Status::kInvalidConfig.
  explicit OcpQp(const Dims& dims)
      : dims_(dims), n_(dims.sized_horizon()), stages_(static_cast<size_t>(n_ + 1)) {}
  explicit OcpQp(int N) : OcpQp(Dims{N}) {}

  static Validation validate(const Dims& dims) noexcept { return dims.validate(); }
  bool configured() const noexcept { return dims_.valid(); }
  Validation validation() const noexcept { return dims_.validate(); }

  int horizon() const noexcept { return n_; }
  Stage& operator[](int k) noexcept { return stages_[static_cast<size_t>(k)]; }
  const Stage& operator[](int k) const noexcept { return stages_[static_cast<size_t>(k)]; }

 private:
  Dims dims_;  // as given
  int n_;
  std::vector<Stage> stages_;
};

namespace detail {

// NaN/Inf detector for data that must be finite: x * 0 is NaN exactly when x is not finite,
// and a packet-wise sum of those is much cheaper than a branch per coefficient.
template <typename Derived>
auto nonfinite_probe(const Eigen::MatrixBase<Derived>& m) {
  using S = typename Derived::Scalar;
  if constexpr (Derived::SizeAtCompileTime == 0) {
    return S(0);
  } else {
    return (m.array() * S(0)).sum();
  }
}

// Bounds may be infinite but not NaN, and lb <= ub with some finite value between them (a
// lower bound of +inf or an upper one of -inf admits none); returns kNanInput, kInfeasible or
// kOk.
template <typename Derived>
Status check_bounds(const Eigen::MatrixBase<Derived>& lb, const Eigen::MatrixBase<Derived>& ub) {
  if constexpr (Derived::SizeAtCompileTime == 0) {
    return Status::kOk;
  } else {
    using S = typename Derived::Scalar;
    constexpr S inf = std::numeric_limits<S>::infinity();
    if ((lb.array() <= ub.array()).all() && (lb.array() < inf).all() && (ub.array() > -inf).all())
      return Status::kOk;
    if (lb.hasNaN() || ub.hasNaN()) return Status::kNanInput;
    return Status::kInfeasible;
  }
}

}  // namespace detail

/// Data check run by the solver before every solve (cheap, no allocation): kInvalidConfig for
/// a problem built from invalid dims, kNanInput when data
/// the QP reads is NaN/Inf (bounds may be +-inf), kInfeasible when a lower bound exceeds its
/// upper bound or no finite value satisfies a bound (lb = +inf, ub = -inf), kInvalidArgument for negative slack penalties, kOk otherwise. Data that the QP
/// never reads (x bounds of stage 0; A, B, b, R, S, r, D, u bounds of stage N) is not checked.
template <typename Scalar, int NX, int NU, int NG>
Status check_problem(const OcpQp<Scalar, NX, NU, NG>& qp) noexcept {
  if (!qp.configured()) return Status::kInvalidConfig;
  const int N = qp.horizon();
  Scalar probe(0);
  bool nan = false;
  Status other = Status::kOk;
  auto note = [&](Status s) {
    if (s == Status::kNanInput)
      nan = true;
    else
      other = worst(other, s);
  };
  for (int k = 0; k <= N; ++k) {
    const auto& s = qp[k];
    probe += detail::nonfinite_probe(s.Q) + detail::nonfinite_probe(s.q) +
             detail::nonfinite_probe(s.C);
    if (k < N) {
      probe += detail::nonfinite_probe(s.A) + detail::nonfinite_probe(s.B) +
               detail::nonfinite_probe(s.b) + detail::nonfinite_probe(s.S) +
               detail::nonfinite_probe(s.R) + detail::nonfinite_probe(s.r) +
               detail::nonfinite_probe(s.D);
      note(detail::check_bounds(s.u_lb, s.u_ub));
    }
    if (k > 0) note(detail::check_bounds(s.x_lb, s.x_ub));
    note(detail::check_bounds(s.g_lb, s.g_ub));
    for (int j = 0; j < NG; ++j) {
      if (!s.soft[static_cast<size_t>(j)]) continue;
      const Scalar w[4] = {s.Z_lb(j), s.Z_ub(j), s.z_lb(j), s.z_ub(j)};
      for (Scalar v : w) {
        if (!std::isfinite(v))
          nan = true;
        else if (v < Scalar(0))
          note(Status::kInvalidArgument);
      }
    }
  }
  // A NaN anywhere outranks everything else: the rest of the data cannot be trusted.
  if (nan || !(probe == Scalar(0))) return Status::kNanInput;
  return other;
}

}  // namespace gust::mpc
