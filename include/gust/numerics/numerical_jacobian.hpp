// Central-difference Jacobians of fixed-size vector functions: the fallback of the generic
// EKF when a model has no analytic Jacobian, and the reference every analytic Jacobian in
// gust is tested against. Step h_i = h_rel · max(1, |x_i|) balances truncation (O(h²)) and
// rounding (O(ε/h)) error; the default h_rel = ε^(1/3) is the classic optimum.
#pragma once

#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>

#include <Eigen/Core>

namespace gust {

template <typename Scalar>
Scalar default_central_difference_step() {
  return std::cbrt(std::numeric_limits<Scalar>::epsilon());
}

/// J = ∂f/∂x at x by central differences; f: Vec<N> → Vec<M> (fixed sizes).
template <typename F, typename Derived>
auto numerical_jacobian(const F& f, const Eigen::MatrixBase<Derived>& x,
                        typename Derived::Scalar h_rel = default_central_difference_step<
                            typename Derived::Scalar>()) {
  using S = typename Derived::Scalar;
  using In = Eigen::Matrix<S, Derived::RowsAtCompileTime, 1>;
  using Out = std::decay_t<decltype(f(std::declval<In>()).eval())>;
  constexpr int N = Derived::RowsAtCompileTime;
  constexpr int M = Out::RowsAtCompileTime;
  Eigen::Matrix<S, M, N> J;
  In xp = x;
  In xm = x;
  for (int i = 0; i < N; ++i) {
    using std::abs;
    const S h = h_rel * (abs(x(i)) > S(1) ? abs(x(i)) : S(1));
    xp(i) = x(i) + h;
    xm(i) = x(i) - h;
    J.col(i) = (f(xp) - f(xm)) / (xp(i) - xm(i));
    xp(i) = x(i);
    xm(i) = x(i);
  }
  return J;
}

/// Jacobian on a manifold: J_ij = ∂ minus(f(plus(x, h e_j)), f(x))_i / ∂h, for states with a
/// boxplus/boxminus structure (e.g. a quaternion with a 3-vector chart). `plus(x, dx)` and
/// `minus(y, y0)` are callables; TangentIn / TangentOut are the tangent dimensions.
template <int TangentOut, int TangentIn, typename Scalar, typename X, typename F, typename Plus,
          typename Minus>
Eigen::Matrix<Scalar, TangentOut, TangentIn> numerical_jacobian_manifold(
    const F& f, const X& x, const Plus& plus, const Minus& minus,
    Scalar h = default_central_difference_step<Scalar>()) {
  Eigen::Matrix<Scalar, TangentOut, TangentIn> J;
  const auto y0 = f(x);
  for (int i = 0; i < TangentIn; ++i) {
    Eigen::Matrix<Scalar, TangentIn, 1> dx = Eigen::Matrix<Scalar, TangentIn, 1>::Zero();
    dx(i) = h;
    const auto yp = f(plus(x, dx));
    dx(i) = -h;
    const auto ym = f(plus(x, dx));
    J.col(i) = (minus(yp, y0) - minus(ym, y0)) / (Scalar(2) * h);
  }
  return J;
}

}  // namespace gust
