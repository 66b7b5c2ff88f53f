// Test support for the structured QP solver: a random structured-QP generator, a dense
// reformulation of the OCP QP, an independent dense reference solver (primal-dual interior
// point on the dense KKT system, run to ~1e-14, followed by an exact crossover solve on the
// identified active set), and a KKT checker on the dense form. Nothing here uses the solver's
// own code paths (no Riccati recursion, no gust::mpc internals): only the problem/solution
// data structures are shared.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Dense>

#include "gust/mpc/qp/problem.hpp"
#include "gust/mpc/qp/solution.hpp"

namespace qp_test {

using Eigen::MatrixXd;
using Eigen::VectorXd;
constexpr double kInf = std::numeric_limits<double>::infinity();

// min 1/2 z'Hz + h'z  s.t.  E z = e,  G z >= f.
struct DenseQp {
  MatrixXd H, E, G;
  VectorXd h, e, f;
};

struct DenseSolution {
  VectorXd z, y, lam;
  bool converged = false;
  bool exact = false;  // crossover succeeded (vertex solution to rounding)
  int iterations = 0;
};

// Variable layout of the dense form of an OCP QP: u_0, x_1, u_1, x_2, ..., u_{N-1}, x_N, then
// one slack per present side of each soft row.
template <int NX, int NU, int NG>
struct Layout {
  int N = 0;
  int n_traj = 0;
  std::vector<int> slack_lb, slack_ub;  // (k * NG + j) -> slack index or -1
  int n = 0;
  int u(int k) const { return k * (NX + NU); }
  int x(int k) const { return (k - 1) * (NX + NU) + NU; }  // k >= 1
};

template <int NX, int NU, int NG>
Layout<NX, NU, NG> make_layout(const gust::mpc::OcpQp<double, NX, NU, NG>& qp) {
  Layout<NX, NU, NG> L;
  L.N = qp.horizon();
  L.n_traj = L.N * (NX + NU);
  L.slack_lb.assign(static_cast<size_t>((L.N + 1) * NG), -1);
  L.slack_ub.assign(static_cast<size_t>((L.N + 1) * NG), -1);
  int n = L.n_traj;
  for (int k = 0; k <= L.N; ++k)
    for (int j = 0; j < NG; ++j) {
      if (!qp[k].soft[static_cast<size_t>(j)]) continue;
      if (std::isfinite(qp[k].g_lb(j))) L.slack_lb[static_cast<size_t>(k * NG + j)] = n++;
      if (std::isfinite(qp[k].g_ub(j))) L.slack_ub[static_cast<size_t>(k * NG + j)] = n++;
    }
  L.n = n;
  return L;
}

template <int NX, int NU, int NG>
DenseQp make_dense(const gust::mpc::OcpQp<double, NX, NU, NG>& qp,
                   const Eigen::Matrix<double, NX, 1>& x0, const Layout<NX, NU, NG>& L) {
  const int N = L.N;
  DenseQp d;
  d.H = MatrixXd::Zero(L.n, L.n);
  d.h = VectorXd::Zero(L.n);
  d.E = MatrixXd::Zero(N * NX, L.n);
  d.e = VectorXd::Zero(N * NX);
  std::vector<VectorXd> grows;
  std::vector<double> fs;
  auto add_ineq = [&](const VectorXd& a, double f) {
    grows.push_back(a);
    fs.push_back(f);
  };
  for (int k = 0; k <= N; ++k) {
    const auto& s = qp[k];
    if (k >= 1) {
      d.H.block(L.x(k), L.x(k), NX, NX) += s.Q;
      d.h.segment(L.x(k), NX) += s.q;
    }
    if (k < N) {
      d.H.block(L.u(k), L.u(k), NU, NU) += s.R;
      d.h.segment(L.u(k), NU) += s.r;
      if (k >= 1) {
        d.H.block(L.u(k), L.x(k), NU, NX) += s.S;
        d.H.block(L.x(k), L.u(k), NX, NU) += s.S.transpose();
      } else {
        d.h.segment(L.u(0), NU) += s.S * x0;
      }
      // x_{k+1} - A x_k - B u_k = b_k
      d.E.block(k * NX, L.x(k + 1), NX, NX) = MatrixXd::Identity(NX, NX);
      d.E.block(k * NX, L.u(k), NX, NU) = -s.B;
      d.e.segment(k * NX, NX) = s.b;
      if (k >= 1)
        d.E.block(k * NX, L.x(k), NX, NX) = -s.A;
      else
        d.e.segment(0, NX) += s.A * x0;
      for (int i = 0; i < NU; ++i) {
        VectorXd a = VectorXd::Zero(L.n);
        a(L.u(k) + i) = 1.0;
        if (std::isfinite(s.u_lb(i))) add_ineq(a, s.u_lb(i));
        if (std::isfinite(s.u_ub(i))) add_ineq(-a, -s.u_ub(i));
      }
    }
    if (k >= 1)
      for (int i = 0; i < NX; ++i) {
        VectorXd a = VectorXd::Zero(L.n);
        a(L.x(k) + i) = 1.0;
        if (std::isfinite(s.x_lb(i))) add_ineq(a, s.x_lb(i));
        if (std::isfinite(s.x_ub(i))) add_ineq(-a, -s.x_ub(i));
      }
    if constexpr (NG > 0) for (int j = 0; j < NG; ++j) {
      VectorXd a = VectorXd::Zero(L.n);
      double c = 0.0;  // constant part (x_0 terms)
      if (k >= 1)
        a.segment(L.x(k), NX) = s.C.row(j).transpose();
      else
        c = s.C.row(j).dot(x0);
      if (k < N) a.segment(L.u(k), NU) = s.D.row(j).transpose();
      const int il = L.slack_lb[static_cast<size_t>(k * NG + j)];
      const int iu = L.slack_ub[static_cast<size_t>(k * NG + j)];
      if (std::isfinite(s.g_lb(j))) {
        VectorXd al = a;
        if (il >= 0) al(il) = 1.0;
        add_ineq(al, s.g_lb(j) - c);
      }
      if (std::isfinite(s.g_ub(j))) {
        VectorXd au = -a;
        if (iu >= 0) au(iu) = 1.0;
        add_ineq(au, -s.g_ub(j) + c);
      }
      if (il >= 0) {
        d.H(il, il) += s.Z_lb(j);
        d.h(il) += s.z_lb(j);
        VectorXd b = VectorXd::Zero(L.n);
        b(il) = 1.0;
        add_ineq(b, 0.0);
      }
      if (iu >= 0) {
        d.H(iu, iu) += s.Z_ub(j);
        d.h(iu) += s.z_ub(j);
        VectorXd b = VectorXd::Zero(L.n);
        b(iu) = 1.0;
        add_ineq(b, 0.0);
      }
    }
  }
  d.G = MatrixXd::Zero(static_cast<int>(grows.size()), L.n);
  d.f = VectorXd::Zero(static_cast<int>(grows.size()));
  for (size_t i = 0; i < grows.size(); ++i) {
    d.G.row(static_cast<int>(i)) = grows[i].transpose();
    d.f(static_cast<int>(i)) = fs[i];
  }
  return d;
}

// Lawson-Hanson non-negative least squares: min |A l - b| s.t. l >= 0.
inline VectorXd nnls(const MatrixXd& A, const VectorXd& b) {
  const int n = static_cast<int>(A.cols());
  VectorXd l = VectorXd::Zero(n);
  std::vector<bool> in_p(static_cast<size_t>(n), false);
  const double tol = 1e-13 * (1.0 + A.lpNorm<Eigen::Infinity>() * (1.0 + b.lpNorm<Eigen::Infinity>()));
  auto solve_p = [&]() {
    std::vector<int> idx;
    for (int j = 0; j < n; ++j)
      if (in_p[static_cast<size_t>(j)]) idx.push_back(j);
    MatrixXd Ap(A.rows(), static_cast<int>(idx.size()));
    for (size_t c = 0; c < idx.size(); ++c) Ap.col(static_cast<int>(c)) = A.col(idx[c]);
    const VectorXd sp = Ap.completeOrthogonalDecomposition().solve(b);
    VectorXd s = VectorXd::Zero(n);
    for (size_t c = 0; c < idx.size(); ++c) s(idx[c]) = sp(static_cast<int>(c));
    return s;
  };
  for (int outer = 0; outer < 3 * n + 10; ++outer) {
    const VectorXd w = A.transpose() * (b - A * l);
    int jmax = -1;
    double wmax = tol;
    for (int j = 0; j < n; ++j)
      if (!in_p[static_cast<size_t>(j)] && w(j) > wmax) {
        wmax = w(j);
        jmax = j;
      }
    if (jmax < 0) break;
    in_p[static_cast<size_t>(jmax)] = true;
    for (int inner = 0; inner < 3 * n + 10; ++inner) {
      const VectorXd sv = solve_p();
      double alpha = 1.0;
      bool ok = true;
      for (int j = 0; j < n; ++j)
        if (in_p[static_cast<size_t>(j)] && sv(j) <= 0.0) {
          ok = false;
          alpha = std::min(alpha, l(j) / (l(j) - sv(j)));
        }
      if (ok) {
        l = sv;
        break;
      }
      l += alpha * (sv - l);
      for (int j = 0; j < n; ++j)
        if (in_p[static_cast<size_t>(j)] && l(j) <= 1e-300) {
          in_p[static_cast<size_t>(j)] = false;
          l(j) = 0.0;
        }
    }
  }
  return l;
}

// Crossover: the equality-constrained QP of the active set {t < lam} solved exactly, accepted
// (out.exact) only with a KKT certificate.
inline bool crossover(const DenseQp& d, const VectorXd& t, const VectorXd& lam, double scale,
                      DenseSolution& out) {
  const int n = static_cast<int>(d.H.rows());
  const int me = static_cast<int>(d.E.rows());
  const int mi = static_cast<int>(d.G.rows());
  // Crossover: solve the equality-constrained QP of the identified active set exactly
  // (complete orthogonal decomposition: duplicate/redundant active rows are fine).
  std::vector<int> act;
  for (int i = 0; i < mi; ++i)
    if (t(i) < lam(i)) act.push_back(i);
  const int na = static_cast<int>(act.size());
  MatrixXd M = MatrixXd::Zero(n + me + na, n + me + na);
  VectorXd b(n + me + na);
  M.topLeftCorner(n, n) = d.H;
  M.block(0, n, n, me) = d.E.transpose();
  M.block(n, 0, me, n) = d.E;
  b.head(n) = -d.h;
  b.segment(n, me) = d.e;
  for (int a = 0; a < na; ++a) {
    M.block(0, n + me + a, n, 1) = d.G.row(act[static_cast<size_t>(a)]).transpose();
    M.block(n + me + a, 0, 1, n) = d.G.row(act[static_cast<size_t>(a)]);
    b(n + me + a) = d.f(act[static_cast<size_t>(a)]);
  }
  const Eigen::CompleteOrthogonalDecomposition<MatrixXd> cod(M);
  VectorXd s = cod.solve(b);
  // Iterative refinement (the KKT matrix of a degenerate active set is singular but the
  // system consistent; refinement removes the rounding of the rank decision).
  for (int r = 0; r < 3; ++r) s += cod.solve(b - M * s);
  const VectorXd zc = s.head(n);
  // Active rows may be linearly dependent (duplicates, equal bounds): the multipliers are then
  // not unique and the crossover's minimum-norm ones may be negative. The point is accepted
  // as the exact reference when it is feasible and a non-negative multiplier vector on the
  // active rows (found by NNLS in the null space complement of the dynamics) makes the
  // Lagrangian stationary: a KKT certificate, so (by strict convexity) the unique optimum.
  const double viol = mi > 0 ? (d.f - d.G * zc).maxCoeff() : 0.0;
  const double zs = 1.0 + zc.lpNorm<Eigen::Infinity>();
  const VectorXd g = d.H * zc + d.h;
  // Project out range(E'): P = I - E'(E E')^-1 E.
  const Eigen::LDLT<MatrixXd> EEt(d.E * d.E.transpose());
  auto proj = [&](const MatrixXd& Mat) -> MatrixXd {
    return Mat - d.E.transpose() * EEt.solve(d.E * Mat);
  };
  MatrixXd Ga(n, na);
  for (int a = 0; a < na; ++a) Ga.col(a) = d.G.row(act[static_cast<size_t>(a)]).transpose();
  // Eigen's triangular solve binds a reference to the data of a 0-column right-hand side
  // (UBSan: null reference), so the empty active set skips the projection.
  const MatrixXd PGa = na > 0 ? proj(Ga) : MatrixXd(n, 0);
  const VectorXd Pg = proj(g);
  const VectorXd la = na > 0 ? nnls(PGa, Pg) : VectorXd();
  const double dres = (na > 0 ? (PGa * la - Pg) : Pg).lpNorm<Eigen::Infinity>();
#ifdef QP_TEST_DEBUG
  std::printf("crossover: na %d dres %.2e viol %.2e eq %.2e\n", na, dres, viol,
              (d.E * zc - d.e).lpNorm<Eigen::Infinity>());
#endif
  // The active rows must hold with equality (the crossover system may be inconsistent when
  // the guessed active set is wrong; then the COD returns a least-squares point).
  double tight = 0.0;
  for (int a = 0; a < na; ++a)
    tight = std::max(tight, std::abs(d.G.row(act[static_cast<size_t>(a)]).dot(zc) -
                                     d.f(act[static_cast<size_t>(a)])));
  if (dres < 1e-11 * scale && viol < 1e-11 * zs && tight < 1e-11 * zs &&
      (d.E * zc - d.e).lpNorm<Eigen::Infinity>() < 1e-11 * zs) {
    out.z = zc;
    VectorXd lc = VectorXd::Zero(mi);
    for (int a = 0; a < na; ++a) lc(act[static_cast<size_t>(a)]) = la(a);
    out.lam = lc;
    out.y = EEt.solve(d.E * (g - d.G.transpose() * lc));
    out.exact = true;
  }
  return out.exact;
}

// Dense Mehrotra predictor-corrector on the full KKT matrix, then crossover.
inline DenseSolution dense_solve(const DenseQp& d, int max_iter = 200) {
  // The interior point iteration runs on a copy whose inequalities are relaxed by ~1e-7: the
  // degenerate instances (equal bounds, bounds exactly at the only feasible value) have no
  // strictly feasible point, which interior point methods need. It only has to identify the
  // active set; the crossover then solves the original problem exactly and certifies it.
  DenseQp dr = d;
  if (dr.f.size() > 0) dr.f.array() -= 1e-7 * (1.0 + dr.f.array().abs());
  const int n = static_cast<int>(d.H.rows());
  const int me = static_cast<int>(d.E.rows());
  const int mi = static_cast<int>(d.G.rows());
  DenseSolution out;
  VectorXd z = VectorXd::Zero(n), y = VectorXd::Zero(me);
  VectorXd t = (d.G * z - dr.f).cwiseMax(1.0);
  VectorXd lam = t.cwiseInverse();
  // Newton systems reduced to [H + G'WG, E'; E, 0] (W = lam / t), solved by LU with one step
  // of iterative refinement. The iteration only has to identify the active set: the
  // crossover below makes the reference exact, and certifies it.
  MatrixXd K(n + me, n + me);
  VectorXd rhs(n + me);
  const double scale = 1.0 + std::max({d.h.lpNorm<Eigen::Infinity>(), d.e.lpNorm<Eigen::Infinity>(),
                                       mi > 0 ? d.f.lpNorm<Eigen::Infinity>() : 0.0});
  for (int it = 0; it < max_iter; ++it) {
    out.iterations = it;
    const VectorXd rd = d.H * z + d.h - d.E.transpose() * y - d.G.transpose() * lam;
    const VectorXd re = d.E * z - d.e;
    const VectorXd rp = d.G * z - dr.f - t;
    const double mu = mi > 0 ? t.dot(lam) / mi : 0.0;
    const double res = std::max({rd.lpNorm<Eigen::Infinity>(), re.lpNorm<Eigen::Infinity>(),
                                 mi > 0 ? rp.lpNorm<Eigen::Infinity>() : 0.0});
#ifdef QP_TEST_DEBUG
    std::printf("dense it %d res %.2e mu %.2e tmin %.2e lmin %.2e\n", it, res, mu,
                mi > 0 ? t.minCoeff() : 0.0, mi > 0 ? lam.minCoeff() : 0.0);
#endif
    if (res < 1e-8 * scale && mu < 1e-11 * scale) out.converged = true;
    // Try the crossover as soon as the active set is likely identified (ill-conditioning
    // may stall the iteration later on degenerate problems).
    if (mu < 1e-9 * scale) {
      // Candidate active sets: t < lam (strictly complementary rows), then "nearly tight"
      // rows at a few thresholds (weakly active rows, lam ~ t ~ 0). Each candidate is only
      // accepted with the crossover's KKT certificate, so trying several is safe.
      bool ok = crossover(d, t, lam, scale, out);
      for (double c : {1e-6, 1e-5, 1e-8, 1e-4}) {
        if (ok) break;
        ok = crossover(d, t, VectorXd::Constant(mi, c * scale), scale, out);
      }
      if (ok) {
        out.converged = true;
        return out;
      }
    }
    if (out.converged) break;
    const VectorXd W = lam.cwiseQuotient(t);
    K.setZero();
    K.topLeftCorner(n, n) = d.H + d.G.transpose() * W.asDiagonal() * d.G;
    K.topRightCorner(n, me) = d.E.transpose();
    K.bottomLeftCorner(me, n) = d.E;
    // Symmetric equilibration (lam / t spans many orders of magnitude near the solution).
    VectorXd Ds(n + me);
    for (int i = 0; i < n + me; ++i) {
      const double m = K.row(i).cwiseAbs().maxCoeff();
      Ds(i) = m > 0.0 ? 1.0 / std::sqrt(m) : 1.0;
    }
    const MatrixXd Ks = Ds.asDiagonal() * K * Ds.asDiagonal();
    Eigen::PartialPivLU<MatrixXd> lu(Ks);
    auto solve = [&](const VectorXd& rc, VectorXd& dz, VectorXd& dy, VectorXd& dt, VectorXd& dl) {
      rhs.head(n) = -rd + d.G.transpose() * (rc.cwiseQuotient(t) - W.cwiseProduct(rp));
      rhs.tail(me) = -re;
      auto ksolve = [&](const VectorXd& b) -> VectorXd {
        return Ds.cwiseProduct(lu.solve(Ds.cwiseProduct(b)));
      };
      VectorXd sol = ksolve(rhs);
      for (int r = 0; r < 2; ++r) sol += ksolve(rhs - K * sol);
      dz = sol.head(n);
      dy = -sol.tail(me);
      dt = d.G * dz + rp;
      dl = (rc - lam.cwiseProduct(dt)).cwiseQuotient(t);
    };
    auto max_step = [&](const VectorXd& dt, const VectorXd& dl) {
      double a = 1.0;
      for (int i = 0; i < mi; ++i) {
        if (dt(i) < 0) a = std::min(a, -t(i) / dt(i));
        if (dl(i) < 0) a = std::min(a, -lam(i) / dl(i));
      }
      return a;
    };
    VectorXd dz, dy, dt, dl;
    const VectorXd rc_aff = -t.cwiseProduct(lam);
    solve(rc_aff, dz, dy, dt, dl);
    const double a_aff = max_step(dt, dl);
    const double mu_aff = mi > 0 ? (t + a_aff * dt).dot(lam + a_aff * dl) / mi : 0.0;
    const double sigma = mu > 0 ? std::pow(mu_aff / mu, 3) : 0.0;
    const VectorXd rc = rc_aff + VectorXd::Constant(mi, sigma * mu) - dt.cwiseProduct(dl);
    solve(rc, dz, dy, dt, dl);
    const double a = std::min(1.0, 0.995 * max_step(dt, dl));
    z += a * dz;
    y += a * dy;
    t += a * dt;
    lam += a * dl;
    t = t.cwiseMax(1e-300);
    lam = lam.cwiseMax(1e-300);
  }
  out.z = z;
  out.y = y;
  out.lam = lam;
  return out;
}

// Dense primal vector of a structured solution.
template <int NX, int NU, int NG>
VectorXd primal_of(const gust::mpc::OcpQpSolution<double, NX, NU, NG>& sol,
                   const Layout<NX, NU, NG>& L) {
  VectorXd z = VectorXd::Zero(L.n);
  for (int k = 0; k < L.N; ++k) {
    z.segment(L.u(k), NU) = sol.u[static_cast<size_t>(k)];
    z.segment(L.x(k + 1), NX) = sol.x[static_cast<size_t>(k + 1)];
  }
  for (int k = 0; k <= L.N; ++k)
    for (int j = 0; j < NG; ++j) {
      const int il = L.slack_lb[static_cast<size_t>(k * NG + j)];
      const int iu = L.slack_ub[static_cast<size_t>(k * NG + j)];
      if (il >= 0) z(il) = sol.s_lb[static_cast<size_t>(k)](j);
      if (iu >= 0) z(iu) = sol.s_ub[static_cast<size_t>(k)](j);
    }
  return z;
}

// Scaled KKT residuals of a structured solution, evaluated on the dense form (the dense
// multipliers are mapped from the structured ones by the documented sign conventions; the
// slack-bound multipliers are Z s + z - lam_g).
struct KktReport {
  double stat = 0, eq = 0, ineq = 0, dual = 0, comp = 0;
  double worst() const { return std::max({stat, eq, ineq, dual, comp}); }
};

template <int NX, int NU, int NG>
KktReport dense_kkt(const gust::mpc::OcpQp<double, NX, NU, NG>& qp,
                    const Eigen::Matrix<double, NX, 1>& x0,
                    const gust::mpc::OcpQpSolution<double, NX, NU, NG>& sol,
                    const Layout<NX, NU, NG>& L, const DenseQp& d) {
  const int N = L.N;
  const VectorXd z = primal_of(sol, L);
  VectorXd y(N * NX);
  for (int k = 0; k < N; ++k) y.segment(k * NX, NX) = sol.pi[static_cast<size_t>(k)];
  // Multipliers in the order make_dense() emitted the inequalities.
  std::vector<double> lam;
  for (int k = 0; k <= N; ++k) {
    const auto& s = qp[k];
    const auto kk = static_cast<size_t>(k);
    if (k < N)
      for (int i = 0; i < NU; ++i) {
        if (std::isfinite(s.u_lb(i))) lam.push_back(sol.lam_u_lb[kk](i));
        if (std::isfinite(s.u_ub(i))) lam.push_back(sol.lam_u_ub[kk](i));
      }
    if (k >= 1)
      for (int i = 0; i < NX; ++i) {
        if (std::isfinite(s.x_lb(i))) lam.push_back(sol.lam_x_lb[kk](i));
        if (std::isfinite(s.x_ub(i))) lam.push_back(sol.lam_x_ub[kk](i));
      }
    for (int j = 0; j < NG; ++j) {
      const int il = L.slack_lb[static_cast<size_t>(k * NG + j)];
      const int iu = L.slack_ub[static_cast<size_t>(k * NG + j)];
      if (std::isfinite(s.g_lb(j))) lam.push_back(sol.lam_g_lb[kk](j));
      if (std::isfinite(s.g_ub(j))) lam.push_back(sol.lam_g_ub[kk](j));
      if (il >= 0)
        lam.push_back(s.Z_lb(j) * sol.s_lb[kk](j) + s.z_lb(j) - sol.lam_g_lb[kk](j));
      if (iu >= 0)
        lam.push_back(s.Z_ub(j) * sol.s_ub[kk](j) + s.z_ub(j) - sol.lam_g_ub[kk](j));
    }
  }
  const VectorXd l = Eigen::Map<const VectorXd>(lam.data(), static_cast<int>(lam.size()));
  KktReport r;
  const VectorXd Hz = d.H * z, Ey = d.E.transpose() * y, Gl = d.G.transpose() * l;
  const double sd = 1.0 + std::max({Hz.lpNorm<Eigen::Infinity>(), d.h.lpNorm<Eigen::Infinity>(),
                                    Ey.lpNorm<Eigen::Infinity>(), Gl.lpNorm<Eigen::Infinity>()});
  r.stat = (Hz + d.h - Ey - Gl).lpNorm<Eigen::Infinity>() / sd;
  // Hard-row slacks must be zero, x[0] must be x0.
  double extra = (sol.x[0] - x0).template lpNorm<Eigen::Infinity>();
  for (int k = 0; k <= N; ++k)
    for (int j = 0; j < NG; ++j)
      if (!qp[k].soft[static_cast<size_t>(j)])
        extra = std::max({extra, std::abs(sol.s_lb[static_cast<size_t>(k)](j)),
                          std::abs(sol.s_ub[static_cast<size_t>(k)](j))});
  const VectorXd Ez = d.E * z;
  const double sp = 1.0 + std::max(Ez.lpNorm<Eigen::Infinity>(), d.e.lpNorm<Eigen::Infinity>());
  r.eq = std::max((Ez - d.e).lpNorm<Eigen::Infinity>(), extra) / sp;
  if (d.G.rows() > 0) {
    const VectorXd Gz = d.G * z;
    const double si = 1.0 + std::max(Gz.lpNorm<Eigen::Infinity>(), d.f.lpNorm<Eigen::Infinity>());
    const VectorXd slack = Gz - d.f;
    r.ineq = std::max(0.0, (-slack).maxCoeff()) / si;
    const double sl = 1.0 + l.lpNorm<Eigen::Infinity>();
    r.dual = std::max(0.0, (-l).maxCoeff()) / sl;
    r.comp = (slack.cwiseProduct(l)).lpNorm<Eigen::Infinity>() / (si * sl);
  }
  return r;
}

// ---------------------------------------------------------------------------------------
// Random structured QPs.

struct GenConfig {
  double a_scale = 1.0;         // spectral-radius-ish scale of A (>1: unstable)
  double p_input_bound = 0.7;   // probability that an input side is bounded
  double p_state_bound = 0.15;  // ... a state side (hard)
  double p_equal_input = 0.05;  // lb == ub
  double p_row_present = 0.8;
  double p_soft = 0.5;
  double p_duplicate_row = 0.15;
  double margin = 0.3;          // bounds sit this far (times U(0,1)) from a feasible point
  double p_zero_margin = 0.2;   // ... or exactly at it
  double grad_scale = 5.0;      // cost gradients pushing against the bounds
  bool psd_q = false;           // Q only PSD (rank deficient)
};

template <int NX, int NU, int NG>
void random_qp(std::mt19937& rng, const GenConfig& g, gust::mpc::OcpQp<double, NX, NU, NG>& qp,
               Eigen::Matrix<double, NX, 1>& x0) {
  std::normal_distribution<double> nd(0.0, 1.0);
  std::uniform_real_distribution<double> ud(0.0, 1.0);
  auto randn = [&](int r, int c) {
    MatrixXd m(r, c);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < c; ++j) m(i, j) = nd(rng);
    return m;
  };
  const int N = qp.horizon();
  for (int i = 0; i < NX; ++i) x0(i) = nd(rng);
  // A feasible trajectory: random inputs, states they produce.
  std::vector<Eigen::Matrix<double, NX, 1>> xb(static_cast<size_t>(N + 1));
  std::vector<Eigen::Matrix<double, NU, 1>> ub(static_cast<size_t>(N));
  xb[0] = x0;
  for (int k = 0; k <= N; ++k) {
    auto& s = qp[k];
    constexpr int nz = NX + NU;
    const MatrixXd M = randn(nz, nz) / std::sqrt(double(nz));
    MatrixXd H = M * M.transpose();
    if (g.psd_q) {
      const MatrixXd Mq = randn(NX, 1);
      H.topLeftCorner(NX, NX) = Mq * Mq.transpose();
      H.bottomLeftCorner(NU, NX).setZero();
      H.topRightCorner(NX, NU).setZero();
    }
    H.bottomRightCorner(NU, NU) += 0.1 * MatrixXd::Identity(NU, NU);
    s.Q = H.topLeftCorner(NX, NX);
    s.S = H.bottomLeftCorner(NU, NX);
    s.R = H.bottomRightCorner(NU, NU);
    s.q = g.grad_scale * randn(NX, 1);
    s.r = g.grad_scale * randn(NU, 1);
    s.A = g.a_scale * randn(NX, NX) / std::sqrt(double(NX));
    s.B = randn(NX, NU);
    s.b = 0.1 * randn(NX, 1);
    if (k < N) {
      ub[static_cast<size_t>(k)] = randn(NU, 1);
      xb[static_cast<size_t>(k + 1)] = s.A * xb[static_cast<size_t>(k)] + s.B * ub[static_cast<size_t>(k)] + s.b;
    }
  }
  auto margin = [&]() { return ud(rng) < g.p_zero_margin ? 0.0 : g.margin * ud(rng); };
  for (int k = 0; k <= N; ++k) {
    auto& s = qp[k];
    const auto kk = static_cast<size_t>(k);
    s.u_lb.setConstant(-kInf);
    s.u_ub.setConstant(kInf);
    s.x_lb.setConstant(-kInf);
    s.x_ub.setConstant(kInf);
    if (k < N)
      for (int i = 0; i < NU; ++i) {
        const double v = ub[kk](i);
        if (ud(rng) < g.p_equal_input) {
          s.u_lb(i) = s.u_ub(i) = v;
          continue;
        }
        if (ud(rng) < g.p_input_bound) s.u_lb(i) = v - margin();
        if (ud(rng) < g.p_input_bound) s.u_ub(i) = v + margin();
      }
    if (k >= 1)
      for (int i = 0; i < NX; ++i) {
        const double v = xb[kk](i);
        if (ud(rng) < g.p_state_bound) s.x_lb(i) = v - margin();
        if (ud(rng) < g.p_state_bound) s.x_ub(i) = v + margin();
      }
    if constexpr (NG == 0) continue;
    s.C = randn(NG, NX);
    s.D = randn(NG, NU);
    for (int j = 0; j < NG; ++j) {
      if (j > 0 && ud(rng) < g.p_duplicate_row) {
        s.C.row(j) = s.C.row(j - 1);
        s.D.row(j) = s.D.row(j - 1);
      }
    }
    Eigen::Matrix<double, NG, 1> val = s.C * xb[kk];
    if (k < N) val += s.D * ub[kk];
    for (int j = 0; j < NG; ++j) {
      s.g_lb(j) = -kInf;
      s.g_ub(j) = kInf;
      s.soft[static_cast<size_t>(j)] = false;
      if (ud(rng) > g.p_row_present) continue;
      if (ud(rng) < 0.7) s.g_lb(j) = val(j) - margin();
      if (ud(rng) < 0.7) s.g_ub(j) = val(j) + margin();
      if (ud(rng) < g.p_soft) {
        s.soft[static_cast<size_t>(j)] = true;
        auto pick = [&](double& Z, double& z) {
          const double c = ud(rng);
          if (c < 0.3) {
            Z = 0.0;
            z = 1.0 + 5.0 * ud(rng);
          } else if (c < 0.55) {
            Z = 10.0 * ud(rng) + 0.1;
            z = 0.0;
          } else if (c < 0.8) {
            Z = 10.0 * ud(rng);
            z = 5.0 * ud(rng) + 0.01;
          } else {
            Z = ud(rng);
            z = 1e3;  // exact penalty: behaves like the hard row when feasible
          }
        };
        pick(s.Z_lb(j), s.z_lb(j));
        pick(s.Z_ub(j), s.z_ub(j));
      }
    }
  }
}

// Moves some bounds that are inactive at `z` exactly onto z: weakly active, zero multiplier.
template <int NX, int NU, int NG>
int make_degenerate(std::mt19937& rng, gust::mpc::OcpQp<double, NX, NU, NG>& qp,
                    const VectorXd& z, const Layout<NX, NU, NG>& L) {
  std::uniform_real_distribution<double> ud(0.0, 1.0);
  int moved = 0;
  for (int k = 0; k <= L.N; ++k) {
    auto& s = qp[k];
    if (k < L.N)
      for (int i = 0; i < NU; ++i) {
        const double v = z(L.u(k) + i);
        if (ud(rng) < 0.3 && s.u_lb(i) < v - 1e-6 && s.u_ub(i) > v + 1e-6) {
          if (ud(rng) < 0.5) s.u_lb(i) = v;
          else s.u_ub(i) = v;
          ++moved;
        }
      }
    if (k >= 1)
      for (int i = 0; i < NX; ++i) {
        const double v = z(L.x(k) + i);
        if (ud(rng) < 0.1 && s.x_lb(i) < v - 1e-6 && s.x_ub(i) > v + 1e-6) {
          if (ud(rng) < 0.5) s.x_lb(i) = v;
          else s.x_ub(i) = v;
          ++moved;
        }
      }
  }
  return moved;
}

}  // namespace qp_test
