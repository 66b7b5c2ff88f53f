// MPC-like structured QPs for tests and benchmarks of the QP solver: the quadrotor model of
// issue 6 (x = [p v phi theta psi], u = [T phi_ref theta_ref], thrust per unit mass T) linearized
// at hover and discretized exactly (matrix exponential) at Ts, with the reference
// weights and limits (mav_control_rw's AscTec Hummingbird values) and a terminal weight from
// the discrete algebraic Riccati equation. The QP is written in deviations from hover thrust
// (u_0 = T - g), absolute in the states, so the same A, B serve every stage.
#pragma once

#include <cmath>

#include <Eigen/Dense>

#include "gust/mpc/qp/problem.hpp"

namespace qp_test {

using Mat9 = Eigen::Matrix<double, 9, 9>;
using Mat93 = Eigen::Matrix<double, 9, 3>;
using Vec9 = Eigen::Matrix<double, 9, 1>;
using Vec3d = Eigen::Matrix<double, 3, 1>;

struct HoverConfig {
  double Ts = 0.1;
  double g = 9.81;
  double tau_phi = 0.20, k_phi = 0.85, tau_theta = 0.23, k_theta = 0.86;
  double drag = 0.01;
  double thrust_min = 5.0, thrust_max = 20.0;  // per unit mass [m/s^2]
  double angle_max = 25.0 * 3.14159265358979323846 / 180.0;
  double q_pos[3] = {80, 80, 120};
  double q_vel[3] = {80, 80, 100};
  double q_att[2] = {10, 10};
  double r_thrust = 1, r_phi = 50, r_theta = 50;
  // Soft corridor on the cross-track (y) and altitude (z) errors.
  double e_max = 0.3;
  double soft_Z = 1e3, soft_z = 1e2;
};

// exp(M) by scaling and squaring of a Taylor series (the benchmark's model is small and mild).
template <int D>
Eigen::Matrix<double, D, D> expm(const Eigen::Matrix<double, D, D>& M) {
  const double n = M.cwiseAbs().rowwise().sum().maxCoeff();
  int s = 0;
  while (n / std::pow(2.0, s) > 0.25) ++s;
  const Eigen::Matrix<double, D, D> X = M / std::pow(2.0, s);
  Eigen::Matrix<double, D, D> E = Eigen::Matrix<double, D, D>::Identity();
  Eigen::Matrix<double, D, D> T = Eigen::Matrix<double, D, D>::Identity();
  for (int i = 1; i <= 20; ++i) {
    T = T * X / double(i);
    E += T;
  }
  for (int i = 0; i < s; ++i) E = E * E;
  return E;
}

inline void hover_model(const HoverConfig& c, Mat9& A, Mat93& B) {
  Eigen::Matrix<double, 12, 12> M = Eigen::Matrix<double, 12, 12>::Zero();
  for (int i = 0; i < 3; ++i) {
    M(i, 3 + i) = 1.0;        // p' = v
    M(3 + i, 3 + i) = -c.drag;  // linear drag
  }
  M(3, 7) = c.g;   // vx' = g theta
  M(4, 6) = -c.g;  // vy' = -g phi
  M(5, 9) = 1.0;   // vz' = T - g
  M(6, 6) = -1.0 / c.tau_phi;
  M(6, 10) = c.k_phi / c.tau_phi;
  M(7, 7) = -1.0 / c.tau_theta;
  M(7, 11) = c.k_theta / c.tau_theta;
  const Eigen::Matrix<double, 12, 12> E = expm<12>(M * c.Ts);
  A = E.topLeftCorner<9, 9>();
  B = E.topRightCorner<9, 3>();
}

inline Mat9 stage_Q(const HoverConfig& c) {
  Vec9 q;
  q << c.q_pos[0], c.q_pos[1], c.q_pos[2], c.q_vel[0], c.q_vel[1], c.q_vel[2], c.q_att[0],
      c.q_att[1], 0.0;
  return q.asDiagonal();
}
inline Eigen::Matrix3d stage_R(const HoverConfig& c) {
  return Vec3d(c.r_thrust, c.r_phi, c.r_theta).asDiagonal();
}

// Discrete algebraic Riccati equation by fixed-point iteration (the yaw mode is neither
// controllable nor weighted; its entries stay zero).
inline Mat9 dare(const Mat9& A, const Mat93& B, const Mat9& Q, const Eigen::Matrix3d& R) {
  Mat9 P = Q;
  for (int it = 0; it < 5000; ++it) {
    const Eigen::Matrix3d H = R + B.transpose() * P * B;
    const Eigen::Matrix<double, 3, 9> K = H.ldlt().solve(B.transpose() * P * A);
    Mat9 Pn = Q + A.transpose() * P * A - (B.transpose() * P * A).transpose() * K;
    Pn = 0.5 * (Pn + Pn.transpose()).eval();
    const double d = (Pn - P).cwiseAbs().maxCoeff();
    P = Pn;
    if (d < 1e-12 * (1.0 + P.cwiseAbs().maxCoeff())) break;
  }
  return P;
}

// Reference and disturbance of a deterministic closed-loop scenario at time t: flight along
// x at 1.5 m/s with altitude steps, a lateral gust pushing the vehicle out of its corridor.
struct Scenario {
  static Vec9 reference(double t) {
    Vec9 r = Vec9::Zero();
    r(0) = 1.5 * t;
    r(3) = 1.5;
    r(2) = (static_cast<int>(t / 4.0) % 2 == 0) ? 0.0 : 2.0;
    return r;
  }
  static Vec3d disturbance(double t) {  // acceleration [m/s^2]
    const double gust = t > 2.0 ? 3.0 * std::sin(0.7 * (t - 2.0)) : 0.0;
    return Vec3d(0.4, gust, 0.0);
  }
};

template <int NG>
struct HoverQp {
  HoverConfig cfg;
  Mat9 A, Q, P;
  Mat93 B;
  Eigen::Matrix3d R;

  explicit HoverQp(const HoverConfig& c = HoverConfig{}) : cfg(c) {
    hover_model(cfg, A, B);
    Q = stage_Q(cfg);
    R = stage_R(cfg);
    P = dare(A, B, Q, R);
  }

  // Fills the QP for the horizon starting at time t with the disturbance d (constant over the
  // horizon, like the estimator's force).
  void fill(gust::mpc::OcpQp<double, 9, 3, NG>& qp, double t) const {
    const int N = qp.horizon();
    const Vec3d dist = Scenario::disturbance(t);
    Vec9 b = Vec9::Zero();
    // The disturbance acceleration integrated over one step (constant input through B-like
    // columns of the exact discretization would be more precise; this is a QP benchmark).
    b.segment<3>(3) = cfg.Ts * dist;
    b.segment<3>(0) = 0.5 * cfg.Ts * cfg.Ts * dist;
    for (int k = 0; k <= N; ++k) {
      auto& s = qp[k];
      const Vec9 xr = Scenario::reference(t + k * cfg.Ts);
      s.Q = k < N ? Q : P;
      s.q = -s.Q * xr;
      s.R = R;
      s.r.setZero();
      s.S.setZero();
      s.A = A;
      s.B = B;
      s.b = b;
      s.u_lb << cfg.thrust_min - cfg.g, -cfg.angle_max, -cfg.angle_max;
      s.u_ub << cfg.thrust_max - cfg.g, cfg.angle_max, cfg.angle_max;
      if constexpr (NG == 2) {
        s.C.setZero();
        s.D.setZero();
        s.C(0, 1) = 1.0;  // cross-track: the path runs along x at y = 0
        s.C(1, 2) = 1.0;  // altitude
        s.g_lb << -cfg.e_max, xr(2) - cfg.e_max;
        s.g_ub << cfg.e_max, xr(2) + cfg.e_max;
        s.soft = {true, true};
        s.Z_lb.setConstant(cfg.soft_Z);
        s.Z_ub.setConstant(cfg.soft_Z);
        s.z_lb.setConstant(cfg.soft_z);
        s.z_ub.setConstant(cfg.soft_z);
      }
    }
  }

  // The plant: the same linear model with the scenario's disturbance.
  Vec9 step(const Vec9& x, const Vec3d& u, double t) const {
    const Vec3d dist = Scenario::disturbance(t);
    Vec9 xn = A * x + B * u;
    xn.segment<3>(3) += cfg.Ts * dist;
    xn.segment<3>(0) += 0.5 * cfg.Ts * cfg.Ts * dist;
    return xn;
  }
};

}  // namespace qp_test
