// Seeded random samples for property tests: rotations (uniform, near identity, near 180°,
// near gimbal lock), vectors, and SPD matrices. Deterministic (fixed seeds) so failures replay.
#pragma once

#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace gust_test {

class Rng {
 public:
  explicit Rng(unsigned seed = 12345u) : gen_(seed) {}
  double uniform(double lo = -1.0, double hi = 1.0) {
    return std::uniform_real_distribution<double>(lo, hi)(gen_);
  }
  double normal(double sigma = 1.0) { return std::normal_distribution<double>(0.0, sigma)(gen_); }
  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(gen_); }
  template <int N>
  Eigen::Matrix<double, N, 1> vec(double lo = -1.0, double hi = 1.0) {
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v(i) = uniform(lo, hi);
    return v;
  }
  template <int N>
  Eigen::Matrix<double, N, 1> gaussian(double sigma = 1.0) {
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v(i) = normal(sigma);
    return v;
  }
  Eigen::Vector3d unit_vector() {
    Eigen::Vector3d v;
    do v = gaussian<3>(); while (v.norm() < 1e-6);
    return v.normalized();
  }
  /// Uniformly distributed unit quaternion (normalised 4-d Gaussian), any sign of w.
  Eigen::Quaterniond quaternion() {
    Eigen::Vector4d v;
    do v = gaussian<4>(); while (v.norm() < 1e-6);
    v.normalize();
    return Eigen::Quaterniond(v(3), v(0), v(1), v(2));
  }
  /// Rotation by angle (π − ε), ε ∈ (0, max_eps], about a random axis; random sign of q.
  Eigen::Quaterniond near_half_turn(double max_eps = 1e-6) {
    const double angle = M_PI - uniform(0.0, max_eps);
    Eigen::Quaterniond q(Eigen::AngleAxisd(angle, unit_vector()));
    if (uniform() < 0) q.coeffs() *= -1.0;
    return q;
  }
  /// Euler angles with |roll|, |yaw| ≤ π and pitch within max_eps of ±π/2.
  Eigen::Vector3d near_gimbal_lock(double max_eps = 1e-6) {
    const double sign = uniform() < 0 ? -1.0 : 1.0;
    return Eigen::Vector3d(uniform(-M_PI, M_PI), sign * (M_PI / 2 - uniform(0.0, max_eps)),
                           uniform(-M_PI, M_PI));
  }
  /// Random SPD matrix Q diag(d) Qᵀ with log-uniform eigenvalues d in [min_eig, max_eig] and Q
  /// the orthogonal factor of a Gaussian matrix (Householder QR, Eigen's sign convention).
  /// Plain loops: Eigen's HouseholderQR costs seconds of compile time per size.
  template <int N>
  Eigen::Matrix<double, N, N> spd(double min_eig = 0.1, double max_eig = 10.0) {
    Eigen::Matrix<double, N, N> A;
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j) A(i, j) = normal();
    Eigen::Matrix<double, N, N> V = Eigen::Matrix<double, N, N>::Zero();
    double tau[N];
    for (int k = 0; k < N; ++k) {
      double tail = 0.0;
      for (int i = k + 1; i < N; ++i) tail += A(i, k) * A(i, k);
      const double c0 = A(k, k);
      V(k, k) = 1.0;
      tau[k] = 0.0;
      if (!(tail > std::numeric_limits<double>::min())) continue;
      double beta = std::sqrt(c0 * c0 + tail);
      if (c0 >= 0.0) beta = -beta;
      for (int i = k + 1; i < N; ++i) V(i, k) = A(i, k) / (c0 - beta);
      tau[k] = (beta - c0) / beta;
      for (int j = k; j < N; ++j) {
        double s = 0.0;
        for (int i = k; i < N; ++i) s += V(i, k) * A(i, j);
        for (int i = k; i < N; ++i) A(i, j) -= tau[k] * V(i, k) * s;
      }
    }
    Eigen::Matrix<double, N, N> Q = Eigen::Matrix<double, N, N>::Identity();
    for (int k = N - 1; k >= 0; --k)
      for (int c = 0; c < N; ++c) {
        double s = 0.0;
        for (int i = k; i < N; ++i) s += V(i, k) * Q(i, c);
        for (int i = k; i < N; ++i) Q(i, c) -= tau[k] * V(i, k) * s;
      }
    Eigen::Matrix<double, N, 1> d;
    for (int i = 0; i < N; ++i) d(i) = std::exp(uniform(std::log(min_eig), std::log(max_eig)));
    Eigen::Matrix<double, N, N> P;
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N; ++i) {
        double s = 0.0;
        for (int k = 0; k < N; ++k) s += Q(i, k) * d(k) * Q(j, k);
        P(i, j) = s;
      }
    return P;
  }
  std::mt19937& engine() { return gen_; }

 private:
  std::mt19937 gen_;
};

/// Relative error ‖A − B‖_max / max(1, ‖B‖_max), the measure used against finite differences.
template <typename A, typename B>
double rel_error(const A& a, const B& b) {
  const double scale = std::max(1.0, static_cast<double>(b.cwiseAbs().maxCoeff()));
  return static_cast<double>((a - b).cwiseAbs().maxCoeff()) / scale;
}

}  // namespace gust_test
