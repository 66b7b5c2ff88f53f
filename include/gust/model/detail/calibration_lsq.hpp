// Needs C++ exceptions (offline code: rotor-map calibration); #errors without them.
// The least-squares core of the rotor-map calibration (gust/model/rotor_calibration.hpp):
// y = θᵀ φ(u, V) with φ = [1, V, u, uV, u², u²V] (or [1, u, u²] without voltage terms), solved
// by column-pivoting QR on centred and scaled voltage columns (raw [1, V] columns are nearly
// collinear at V ≈ 12 V), optionally under the monotonicity constraints of
// detail/monotone_lsq.hpp; the covariance σ̂² (XᵀX)⁻¹ comes from the R factor, and θ is mapped
// back exactly to the map's coefficients. Also the fit statistics the calibration reports.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <vector>

#include <Eigen/Dense>

#include "gust/core/exceptions.hpp"
#include "gust/model/detail/monotone_lsq.hpp"

namespace gust {

/// Residual statistics of one fitted map.
struct FitStatistics {
  std::size_t n = 0;        ///< Samples (or plateaus) used.
  double rms = 0.0;         ///< sqrt(mean r²).
  double max_abs = 0.0;     ///< max |r|.
  double r_squared = 0.0;   ///< 1 − SSR / SST.
  double sigma = 0.0;       ///< Residual standard error sqrt(SSR / (n − p)).
};

namespace detail {

struct LsqPoint {
  double u, v, y;
};

struct LsqResult {
  Eigen::Matrix<double, 6, 1> theta = Eigen::Matrix<double, 6, 1>::Zero();  // [x0 y0 x1 y1 x2 y2]
  Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();
  FitStatistics stats;
  int active = 0;
};

// Regressors in the centred voltage vc = (V − V_c) / V_s; `with_v` selects the 6- or 3-term model.
inline Eigen::RowVectorXd lsq_row(double u, double vc, bool with_v) {
  Eigen::RowVectorXd r(with_v ? 6 : 3);
  if (with_v)
    r << 1.0, vc, u, u * vc, u * u, u * u * vc;
  else
    r << 1.0, u, u * u;
  return r;
}

// Least squares of y on φ(u, vc), optionally subject to G θ' >= h (θ' in centred units;
// detail/monotone_lsq.hpp). Throws when the regression is rank deficient.
inline LsqResult solve_lsq(const std::vector<LsqPoint>& pts, double v_center, double v_scale,
                           bool with_v, const Eigen::MatrixXd& G, const Eigen::VectorXd& h) {
  const Eigen::Index p = with_v ? 6 : 3;
  const Eigen::Index n = static_cast<Eigen::Index>(pts.size());
  Eigen::MatrixXd X(n, p);
  Eigen::VectorXd y(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    X.row(k) = lsq_row(pts[k].u, (pts[k].v - v_center) / v_scale, with_v);
    y(k) = pts[k].y;
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(X);
  if (qr.rank() < p)
    throw std::runtime_error(
        "rotor calibration: the regression is rank deficient (need at least 3 distinct "
        "commands, and voltages that vary independently of the command to fit voltage terms)");
  Eigen::VectorXd theta = qr.solve(y);

  // (XᵀX)⁻¹ = P R⁻¹ R⁻ᵀ Pᵀ from X P = Q R.
  const Eigen::MatrixXd R = qr.matrixR().topLeftCorner(p, p).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd Rinv =
      R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(p, p));
  const Eigen::MatrixXd P = qr.colsPermutation();
  const Eigen::MatrixXd XtX_inv = P * Rinv * Rinv.transpose() * P.transpose();

  const int active = G.rows() > 0 ? constrain_least_squares(X, y, G, h, theta) : 0;

  LsqResult out;
  const Eigen::VectorXd r = y - X * theta;
  const double ssr = r.squaredNorm();
  const double sst = (y.array() - y.mean()).square().sum();
  out.stats.n = static_cast<std::size_t>(n);
  out.stats.rms = std::sqrt(ssr / static_cast<double>(n));
  out.stats.max_abs = r.cwiseAbs().maxCoeff();
  out.stats.r_squared = sst > 0 ? 1.0 - ssr / sst : (ssr > 0 ? 0.0 : 1.0);
  out.stats.sigma = std::sqrt(ssr / static_cast<double>(n - p));
  out.active = active;

  // Back to the original coefficients: x_j + y_j V = (x'_j − y'_j V_c / V_s) + (y'_j / V_s) V.
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(6, p);
  if (with_v) {
    for (int j = 0; j < 3; ++j) {
      T(2 * j, 2 * j) = 1.0;
      T(2 * j, 2 * j + 1) = -v_center / v_scale;
      T(2 * j + 1, 2 * j + 1) = 1.0 / v_scale;
    }
  } else {
    for (int j = 0; j < 3; ++j) T(2 * j, j) = 1.0;
  }
  out.theta = T * theta;
  const double sigma2 = out.stats.sigma * out.stats.sigma;
  out.cov = sigma2 * T * XtX_inv * T.transpose();
  return out;
}

}  // namespace detail
}  // namespace gust
