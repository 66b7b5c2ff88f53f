// Needs C++ exceptions (offline code: rotor-map calibration); #errors without them.
// The monotone thrust fit of the rotor-map calibration (gust/model/rotor_calibration.hpp).
// df/du = (a1 + b1 V) + 2 (a2 + b2 V) u is linear in the coefficients θ and bilinear in
// (u, V), so "df/du >= s_min on a command × voltage rectangle" is exactly one linear
// inequality per corner. The least-squares fit under these (at most 4) inequalities is a
// convex QP, solved exactly by enumerating the active sets, each an equality-constrained
// least squares; when the unconstrained fit already satisfies them both are identical.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <vector>

#include <Eigen/Dense>

#include "gust/core/exceptions.hpp"

namespace gust {
namespace detail {

/// Rows G, h of G θ' >= h for df/du >= min_slope at the corners of [u_lo, u_hi] × [V_min, V_max],
/// θ' in the centred voltage units of the regression (V_min, V_max at −1, +1).
inline void corner_slope_constraints(bool with_v, double min_slope, double u_lo, double u_hi,
                                     Eigen::MatrixXd& G, Eigen::VectorXd& h) {
  const int m = with_v ? 4 : 2;
  G.resize(m, with_v ? 6 : 3);
  h.setConstant(m, min_slope);
  int row = 0;
  for (const double u : {u_lo, u_hi}) {
    if (with_v) {
      for (const double vc : {-1.0, 1.0}) G.row(row++) << 0.0, 0.0, 1.0, vc, 2.0 * u, 2.0 * u * vc;
    } else {
      G.row(row++) << 0.0, 1.0, 2.0 * u;
    }
  }
}

/// The least-squares θ of X θ ≈ y subject to G θ >= h, starting from the unconstrained `theta`
/// (replaced). Returns the number of active constraints. Throws when no active set is feasible.
inline int constrain_least_squares(const Eigen::MatrixXd& X, const Eigen::VectorXd& y,
                                   const Eigen::MatrixXd& G, const Eigen::VectorXd& h,
                                   Eigen::VectorXd& theta) {
  const Eigen::Index p = X.cols();
  const double tol = 1e-12 * std::max(1.0, h.cwiseAbs().maxCoeff());
  const bool feasible = ((G * theta - h).array() >= -tol).all();
  if (!feasible) {
    const Eigen::MatrixXd H = X.transpose() * X;
    const Eigen::VectorXd g = X.transpose() * y;
    const int m = static_cast<int>(G.rows());
    double best = std::numeric_limits<double>::infinity();
    Eigen::VectorXd best_theta = theta;
    for (unsigned set = 1; set < (1u << m); ++set) {
      std::vector<int> rows;
      for (int i = 0; i < m; ++i)
        if (set & (1u << i)) rows.push_back(i);
      const Eigen::Index s = static_cast<Eigen::Index>(rows.size());
      Eigen::MatrixXd K = Eigen::MatrixXd::Zero(p + s, p + s);
      Eigen::VectorXd rhs(p + s);
      K.topLeftCorner(p, p) = H;
      rhs.head(p) = g;
      for (Eigen::Index i = 0; i < s; ++i) {
        K.block(p + i, 0, 1, p) = G.row(rows[static_cast<std::size_t>(i)]);
        K.block(0, p + i, p, 1) = G.row(rows[static_cast<std::size_t>(i)]).transpose();
        rhs(p + i) = h(rows[static_cast<std::size_t>(i)]);
      }
      const Eigen::FullPivLU<Eigen::MatrixXd> lu(K);
      if (!lu.isInvertible()) continue;
      const Eigen::VectorXd sol = lu.solve(rhs);
      const Eigen::VectorXd cand = sol.head(p);
      if (!((G * cand - h).array() >= -tol).all()) continue;
      const double obj = (X * cand - y).squaredNorm();
      if (obj < best) {
        best = obj;
        best_theta = cand;
      }
    }
    if (!std::isfinite(best))
      throw std::runtime_error("rotor calibration: no monotonic fit satisfies the constraints");
    theta = best_theta;
  }
  return static_cast<int>(((G * theta - h).array() <= tol).count());
}

}  // namespace detail
}  // namespace gust
