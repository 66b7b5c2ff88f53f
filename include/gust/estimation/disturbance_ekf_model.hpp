// Process model of the paper's disturbance EKF (§III-A), a model for gust::Ekf: state
// x = [p v φ θ ψ w f_ext η_ext,B] (18), or with GyroBias also b_g (21; w = ω_B + b_g), input
// u = [T̂ η̂_prop], the rigid-body dynamics of §II-A with Euler angles (gust/model/rigid_body.hpp)
// discretised by forward Euler, x_{k+1} = x_k + dt·f(x_k, u_k), except for the position, which
// takes the second-order term of its Taylor series, p_{k+1} = p_k + dt v_k + ½dt² v̇_k (exact
// for an acceleration held over the step, as the input is). Without it the position lags the
// velocity by dt/2 in the model; fused at mocap accuracy, that lag reached the force estimate
// (docs/estimation.md §6). f_ext, η_ext (and b_g) are Gaussian random walks; analytic
// Jacobians; Q = diag(σ²)·dt.
// The prediction computes F P Fᵀ by 3×3 blocks (A has 9 non-zero blocks out of 36, 11 with the
// bias): with F = I + G, G = dt·A plus the position rows' ½dt·G_v·, F P Fᵀ = P + Z + Zᵀ + G Z
// with Z = P Gᵀ, where Z has non-zero columns only for [p v e w] and G Z only the 12×12 block
// of those rows and columns.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "gust/core/index.hpp"
#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/estimation/disturbance_config.hpp"
#include "gust/estimation/disturbance_layout.hpp"
#include "gust/estimation/measurement_models.hpp"
#include "gust/geometry/so3.hpp"
#include "gust/model/rigid_body.hpp"
#include "gust/numerics/covariance.hpp"

namespace gust {

template <typename S = double, bool GyroBias = false>
struct DisturbanceEkfModel {
  using Scalar = S;
  static constexpr bool kGyroBias = GyroBias;
  static constexpr int kStateDim = dist_idx::kDimWith<GyroBias>;
  static constexpr int kInputDim = dist_input_idx::kDim;
  using State = Vec<Scalar, kStateDim>;
  using Tangent = State;
  using Input = DisturbanceInput<Scalar>;
  using Covariance = Mat<Scalar, kStateDim, kStateDim>;
  using InputJacobian = Mat<Scalar, kStateDim, kInputDim>;
  using RigidState = Vec<Scalar, rb_idx::kDim>;

  RigidBody<Scalar> body{};
  Tangent q_density = Tangent::Constant(Scalar(1e-4));  ///< σ² per state: Q = q_density · dt
  DisturbanceStateLimits<Scalar> limits{};

  static DisturbanceEkfModel from_config(const DisturbanceFilterConfig<Scalar>& cfg) {
    DisturbanceEkfModel m;
    m.body = RigidBody<Scalar>(cfg.body);
    m.q_density = cfg.template process_noise_density<kStateDim>();
    m.limits = DisturbanceStateLimits<Scalar>::from_config(cfg);
    return m;
  }

  Wrench<Scalar> wrench(const State& x, const Input& u) const {
    Wrench<Scalar> w;
    w.thrust = u(dist_input_idx::thrust.start);
    w.eta_prop_B = seg(u, dist_input_idx::torque);
    w.f_ext_W = seg(x, dist_idx::force);
    w.eta_ext_B = seg(x, dist_idx::torque);
    return w;
  }

  /// The rigid-body part [p v e ω_B] of x, ω_B = w − b_g.
  static RigidState rigid(const State& x) {
    RigidState r = x.template head<rb_idx::kDim>();
    if constexpr (GyroBias) seg(r, rb_idx::rate) -= seg(x, dist_idx::bias);
    return r;
  }

  /// Continuous-time ẋ = f(x, u): RigidBody's Euler form, ẇ = ω̇, ḟ_ext = η̇_ext = ḃ_g = 0.
  State derivative(const State& x, const Input& u) const {
    State dx;
    dx.template head<rb_idx::kDim>() = body.euler_derivative(rigid(x), wrench(x, u));
    dx.template tail<kStateDim - rb_idx::kDim>().setZero();
    return dx;
  }

  /// Forward Euler, x + dt·f(x, u), plus ½dt² v̇ on the position (file comment).
  State transition(const State& x, const Input& u, Scalar dt) const {
    const State dx = derivative(x, u);
    State xn = x + dt * dx;
    seg(xn, dist_idx::pos) += (Scalar(0.5) * dt * dt) * seg(dx, dist_idx::vel);
    return xn;
  }

  /// A = ∂f/∂x and B = ∂f/∂u of the continuous dynamics (either pointer may be null).
  void continuous_jacobians(const State& x, const Input& u, Covariance* A, InputJacobian* B) const {
    Mat<Scalar, 12, 12> J_x;
    Mat<Scalar, 12, 4> J_u;
    Mat<Scalar, 12, 6> J_d;
    body.euler_jacobians(rigid(x), wrench(x, u), A ? &J_x : nullptr, B ? &J_u : nullptr, A ? &J_d : nullptr);
    if (A != nullptr) {
      A->setZero();
      A->template topLeftCorner<12, 12>() = J_x;
      A->template block<12, 6>(0, dist_idx::force.start) = J_d;
      if constexpr (GyroBias)  // ω_B = w − b_g: ∂f/∂b_g = −∂f/∂w
        A->template block<12, 3>(0, dist_idx::bias.start) = -J_x.template middleCols<3>(rb_idx::rate.start);
    }
    if (B != nullptr) {
      B->setZero();
      B->template topRows<12>() = J_u;
    }
  }

  /// F = ∂x_{k+1}/∂x_k = I + dt·A, plus ½dt²·A_v· (the velocity rows of A) on the position rows.
  void transition_jacobian(const State& x, const Input& u, Scalar dt, Covariance& F) const {
    continuous_jacobians(x, u, &F, nullptr);
    F *= dt;
    F.template middleRows<3>(dist_idx::pos.start) += (Scalar(0.5) * dt) * F.template middleRows<3>(dist_idx::vel.start);
    F.diagonal().array() += Scalar(1);
  }

  /// P_out = F P Fᵀ by blocks (gust::Ekf caps it and adds Q); only the lower triangle is formed
  /// (all that gust::Ekf reads of P_out). Non-zero 3×3 blocks of G = F − I: G_pv = dt I, G_pe =
  /// ½dt G_ve, G_pf = ½dt G_vf, G_ve, G_vf = dt/m I, G_ee, G_ew, G_ww, G_wη = dt J⁻¹, and with the
  /// bias G_eb = −G_ew, G_wb = −G_ww (rows f, η, b are zero). Z = P Gᵀ is built from contiguous columns of P.
  void predict_covariance(const State& x, const Input& u, Scalar dt, const Covariance& P,
                          Covariance& P_out) const {
    const auto J = body.euler_jacobian_blocks(rigid(x), u(dist_input_idx::thrust.start));
    Mat3<Scalar> G[5];  // G_ve, G_ee, G_ew, G_ww, G_wη
    G[0] = dt * J.vel_att;
    G[1] = dt * J.att_att;
    G[2] = dt * J.att_rate;
    G[3] = dt * J.rate_rate;
    G[4] = dt * body.inertia_inverse();
    const Scalar g_vf = dt / body.mass();
    const Scalar half_dt = Scalar(0.5) * dt;
    constexpr int N = kStateDim;
    constexpr int p = dist_idx::pos.start, v = dist_idx::vel.start, e = dist_idx::att.start,
                  w = dist_idx::rate.start, f = dist_idx::force.start, t = dist_idx::torque.start;
    const Scalar* Pd = P.data();
    // With the bias, the columns w of P enter as (w − b): G_ew and G_ww act on ω = w − b.
    const Scalar* Pww = Pd + w * N;
    Mat<Scalar, N, 3> Pw;
    if constexpr (GyroBias) {
      for (int k = 0; k < 3; ++k)
        for (int r = 0; r < N; ++r) Pw(r, k) = P(r, w + k) - P(r, dist_idx::bias.start + k);
      Pww = Pw.data();
    }
    Mat<Scalar, N, 12> Z;  // P Gᵀ, columns [p v e w]
    for (int c = 0; c < 3; ++c) {
      const Scalar *Pv = Pd + (v + c) * N, *Pf = Pd + (f + c) * N;
      const Scalar *Pe = Pd + e * N, *Pt = Pd + t * N;
      Scalar* Zp = Z.data() + (p + c) * N;
      Scalar* Zv = Z.data() + (v + c) * N;
      Scalar* Ze = Z.data() + (e + c) * N;
      Scalar* Zw = Z.data() + (w + c) * N;
      const Mat3<Scalar>&G_ve = G[0], &G_ee = G[1], &G_ew = G[2], &G_ww = G[3], &G_wt = G[4];
      for (int r = 0; r < N; ++r) {
        Zp[r] = dt * Pv[r];
        Zv[r] = g_vf * Pf[r] + ((G_ve(c, 0) * Pe[r] + G_ve(c, 1) * Pe[N + r]) + G_ve(c, 2) * Pe[2 * N + r]);
        Ze[r] = ((G_ee(c, 0) * Pe[r] + G_ee(c, 1) * Pe[N + r]) + G_ee(c, 2) * Pe[2 * N + r]) +
                ((G_ew(c, 0) * Pww[r] + G_ew(c, 1) * Pww[N + r]) + G_ew(c, 2) * Pww[2 * N + r]);
        Zw[r] = ((G_ww(c, 0) * Pww[r] + G_ww(c, 1) * Pww[N + r]) + G_ww(c, 2) * Pww[2 * N + r]) +
                ((G_wt(c, 0) * Pt[r] + G_wt(c, 1) * Pt[N + r]) + G_wt(c, 2) * Pt[2 * N + r]);
      }
    }
    // Z's columns p with G's position rows beyond plain Euler, ½dt G_v· (the ½dt² v̇ term of the
    // transition): Z_p += ½dt Z_v. A separate pass keeps the loop above as plain Euler's.
    for (int c = 0; c < 3; ++c) {
      Scalar* Zp = Z.data() + (p + c) * N;
      const Scalar* Zv = Z.data() + (v + c) * N;
      for (int r = 0; r < N; ++r) Zp[r] += half_dt * Zv[r];
    }
    // W = G Z on the rows [p v e w], lower triangle: W(:, j) = G Z(:, j) by 3-row blocks.
    PackedW W;
    for (int j = 0; j < 12; ++j) {
      const Scalar* z = Z.data() + j * N;
      Scalar* wj = W.column(j);
      Scalar zw[3];
      for (int k = 0; k < 3; ++k) {
        zw[k] = z[w + k];
        if constexpr (GyroBias) zw[k] -= z[dist_idx::bias.start + k];
      }
      for (int b = j / 3; b < 4; ++b)
        for (int a = 0; a < 3; ++a) {
          Scalar s;
          if (b == 0) {
            s = dt * z[v + a];
          } else if (b == 1) {
            s = ((G[0](a, 0) * z[e] + G[0](a, 1) * z[e + 1]) + G[0](a, 2) * z[e + 2]) + g_vf * z[f + a];
          } else if (b == 2) {
            s = ((G[1](a, 0) * z[e] + G[1](a, 1) * z[e + 1]) + G[1](a, 2) * z[e + 2]) +
                ((G[2](a, 0) * zw[0] + G[2](a, 1) * zw[1]) + G[2](a, 2) * zw[2]);
          } else {
            s = ((G[3](a, 0) * zw[0] + G[3](a, 1) * zw[1]) + G[3](a, 2) * zw[2]) +
                ((G[4](a, 0) * z[t] + G[4](a, 1) * z[t + 1]) + G[4](a, 2) * z[t + 2]);
          }
          wj[3 * b + a] = s;
        }
    }
    // G's position rows beyond plain Euler, ½dt G_v·: (G Z)_p += ½dt (G Z)_v (lower triangle:
    // the columns p only).
    for (int j = 0; j < 3; ++j)
      for (int a = 0; a < 3; ++a) W(p + a, j) += half_dt * W(v + a, j);
    assemble_lower(P, Z, W, P_out);
  }

  Tangent process_noise_diagonal(const State&, const Input&, Scalar dt) const { return q_density * dt; }

  Status check_input(const Input& u) const { return limits.check_input(u); }

  /// Keeps the state in its domain (the Euler angles are canonicalised by normalize()).
  bool saturate(State& x) const {
    bool c = detail::clip(seg(x, dist_idx::pos), limits.position);
    c |= detail::clip(seg(x, dist_idx::vel), limits.velocity);
    c |= detail::clip(seg(x, dist_idx::rate), limits.rate);
    c |= detail::clip(seg(x, dist_idx::force), limits.force);
    c |= detail::clip(seg(x, dist_idx::torque), limits.torque);
    if constexpr (GyroBias) c |= detail::clip(seg(x, dist_idx::bias), limits.bias);
    return c;
  }

  /// Canonical Euler angles: φ, ψ wrapped to (−π, π]; past gimbal lock (|θ| > π/2) the same
  /// attitude is re-expressed as (φ + π, ±π − θ, ψ + π), whose Jacobian negates θ's row and
  /// column of P.
  void normalize(State& x, Covariance& P) const {
    const int t = dist_idx::att.start + 1;
    const Scalar half_pi = Scalar(EIGEN_PI / 2);
    Scalar& theta = x(t);
    if (theta > half_pi || theta < -half_pi) {
      theta = wrap_pi(theta);
      if (theta > half_pi || theta < -half_pi) {
        theta = (theta > Scalar(0) ? Scalar(EIGEN_PI) : Scalar(-EIGEN_PI)) - theta;
        x(t - 1) += Scalar(EIGEN_PI);
        x(t + 1) += Scalar(EIGEN_PI);
        P.row(t) *= Scalar(-1);
        P.col(t) *= Scalar(-1);
      }
    }
    x(t - 1) = wrap_pi(x(t - 1));
    x(t + 1) = wrap_pi(x(t + 1));
  }

 private:
  // W's lower triangle by 3-row blocks: column j holds rows [3⌊j/3⌋, 12), packed (90 entries, not
  // 144): W is the largest temporary of predict_covariance(), whose frame sets a
  // microcontroller's worst stack (docs/benchmarks.md, Cortex-M7).
  struct PackedW {
    static constexpr int kOffset[12] = {0, 12, 24, 36, 45, 54, 63, 69, 75, 81, 84, 87};
    Scalar v[90];
    /// Column j, indexed by the row i (valid for i ≥ 3⌊j/3⌋).
    Scalar* column(int j) noexcept { return v + kOffset[j] - 3 * (j / 3); }
    Scalar& operator()(int i, int j) noexcept { return v[kOffset[j] + i - 3 * (j / 3)]; }
    Scalar operator()(int i, int j) const noexcept { return v[kOffset[j] + i - 3 * (j / 3)]; }
  };
  // Lower triangle of P + Z + Zᵀ + W (Z and W have the 12 columns [p v e w]).
  static void assemble_lower(const Covariance& P, const Mat<Scalar, kStateDim, 12>& Z,
                             const PackedW& W, Covariance& out) {
    GUST_UNROLL
    for (int j = 0; j < 12; ++j) {
      for (int i = j; i < kStateDim; ++i) out(i, j) = P(i, j) + Z(i, j);
      for (int i = j; i < 12; ++i) out(i, j) += Z(j, i) + W(i, j);
    }
    for (int j = 12; j < kStateDim; ++j)
      for (int i = j; i < kStateDim; ++i) out(i, j) = P(i, j);
  }
};

}  // namespace gust
