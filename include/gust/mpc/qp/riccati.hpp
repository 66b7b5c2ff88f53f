// The Riccati recursion shared by both QP algorithms (gust::mpc::detail, not public API):
// given stage-local additions to the Hessian (diagonal on x and u, weights on the general rows)
// and to the gradient, it factorizes the equality-constrained LQ problem backwards (value functions P_k, gains K_k), computes the
// affine terms (p_k, k_k) in a second, cheaper backward sweep, and rolls the trajectory and the
// dynamics multipliers forward from x0. This is the classical dynamic-programming solution of
// the OCP's KKT system (e.g. Rao, Wright & Rawlings 1998; Frison & Jorgensen 2013, HPIPM):
// O(N (NX + NU)^3) operations, against O((N NU)^3) for a condensed dense factorization.
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/mpc/detail/small_dense.hpp"
#include "gust/mpc/qp/problem.hpp"

namespace gust::mpc::detail {

template <typename Scalar, int NX, int NU, int NG>
struct RiccatiStage {
  // Written by the algorithm before factorize() / backward().
  Vec<Scalar, NX> diag_x = Vec<Scalar, NX>::Zero();  ///< Added to diag(Q).
  Vec<Scalar, NU> diag_u = Vec<Scalar, NU>::Zero();  ///< Added to diag(R).
  Vec<Scalar, NG> w_g = Vec<Scalar, NG>::Zero();     ///< Row weights: adds [C D]'W[C D].
  Vec<Scalar, NX> lin_x = Vec<Scalar, NX>::Zero();   ///< Added to q.
  Vec<Scalar, NU> lin_u = Vec<Scalar, NU>::Zero();   ///< Added to r.
  Vec<Scalar, NG> lin_g = Vec<Scalar, NG>::Zero();   ///< Adds [C D]'lin_g to (q, r).

  // Factorization (stage k holds P_k, and the gains of u_k).
  Mat<Scalar, NX, NX> P = Mat<Scalar, NX, NX>::Zero();
  Vec<Scalar, NX> p = Vec<Scalar, NX>::Zero();
  Vec<Scalar, NX> Pb = Vec<Scalar, NX>::Zero();  ///< P_{k+1} b_k.
  Mat<Scalar, NU, NU> Huu = Mat<Scalar, NU, NU>::Zero();    ///< R_bar = R + B'P B (+ rows).
  Mat<Scalar, NU, NU> L = Mat<Scalar, NU, NU>::Identity();  ///< Cholesky factor of R_bar.
  Mat<Scalar, NU, NX> G = Mat<Scalar, NU, NX>::Zero();      ///< S_bar = S + B'P A (+ rows).
  Mat<Scalar, NU, NX> K = Mat<Scalar, NU, NX>::Zero();
  Vec<Scalar, NU> kff = Vec<Scalar, NU>::Zero();

  // Trajectory from forward().
  Vec<Scalar, NX> x = Vec<Scalar, NX>::Zero();
  Vec<Scalar, NU> u = Vec<Scalar, NU>::Zero();
  Vec<Scalar, NX> pi = Vec<Scalar, NX>::Zero();
};

template <typename Scalar, int NX, int NU, int NG>
class Riccati {
 public:
  using Problem = OcpQp<Scalar, NX, NU, NG>;
  using Stage = RiccatiStage<Scalar, NX, NU, NG>;

  explicit Riccati(int N) : n_(N), st_(static_cast<size_t>(N + 1)) {}

  int horizon() const noexcept { return n_; }
  Stage& operator[](int k) noexcept { return st_[static_cast<size_t>(k)]; }
  const Stage& operator[](int k) const noexcept { return st_[static_cast<size_t>(k)]; }
  int failed_stage() const noexcept { return failed_; }
  /// Diagonal shifts tried when a reduced input Hessian fails its Cholesky factorization
  /// (0: report kNotPositiveDefinite at once).
  void set_max_regularizations(int n) noexcept { max_regularizations_ = n; }
  int regularizations() const noexcept { return regularizations_; }
  std::size_t bytes() const noexcept { return st_.size() * sizeof(Stage) + sizeof(*this); }

  /// Recomputes the factorization of stages k_top..0 (P_N when k_top = N); stages above k_top
  /// must be up to date. kNotPositiveDefinite when a reduced input Hessian is not SPD.
  Status factorize(const Problem& qp, int k_top) noexcept {
    failed_ = -1;
    if (k_top >= n_) {
      Stage& s = st_[static_cast<size_t>(n_)];
      const auto& d = qp[n_];
      s.P = d.Q;
      s.P.diagonal() += s.diag_x;
      if constexpr (NG > 0) {
        if (!s.w_g.isZero(0)) {
          CW_.noalias() = d.C.transpose() * s.w_g.asDiagonal();
          s.P.noalias() += CW_.lazyProduct(d.C);
        }
      }
      symmetrize(s.P);
      k_top = n_ - 1;
    }
    for (int k = k_top; k >= 0; --k) {
      Stage& s = st_[static_cast<size_t>(k)];
      const auto& d = qp[k];
      const auto& P1 = st_[static_cast<size_t>(k + 1)].P;
      PA_.noalias() = P1.lazyProduct(d.A);
      PB_.noalias() = P1.lazyProduct(d.B);
      s.Pb.noalias() = P1.lazyProduct(d.b);
      s.Huu = d.R;
      s.Huu.diagonal() += s.diag_u;
      s.Huu.noalias() += d.B.transpose().lazyProduct(PB_);
      s.G = d.S;
      s.G.noalias() += d.B.transpose().lazyProduct(PA_);
      if (k > 0) {
        s.P = d.Q;
        s.P.diagonal() += s.diag_x;
        s.P.noalias() += d.A.transpose().lazyProduct(PA_);
      }
      if constexpr (NG > 0) {
        if (!s.w_g.isZero(0)) {
          DW_.noalias() = d.D.transpose() * s.w_g.asDiagonal();
          s.Huu.noalias() += DW_.lazyProduct(d.D);
          s.G.noalias() += DW_.lazyProduct(d.C);
          if (k > 0) {
            CW_.noalias() = d.C.transpose() * s.w_g.asDiagonal();
            s.P.noalias() += CW_.lazyProduct(d.C);
          }
        }
      }
      s.L = s.Huu;
      W_ = s.G;
      if (!cholesky_in_place(s.L)) {
        // Loss of definiteness by cancellation (huge barrier or penalty weights): retry with
        // a small diagonal shift, relative to R_bar's scale, when the caller allows it. The
        // step is then slightly inexact, which the outer iteration tolerates.
        bool ok = false;
        const Scalar scale = s.Huu.cwiseAbs().maxCoeff();
        for (int r = 0; r < max_regularizations_ && !ok && std::isfinite(scale); ++r) {
          const Scalar shift = scale * std::numeric_limits<Scalar>::epsilon() *
                               std::pow(Scalar(100), Scalar(r + 1));
          s.L = s.Huu;
          s.L.diagonal().array() += shift;
          ok = cholesky_in_place(s.L);
          ++regularizations_;
        }
        if (!ok) {
          failed_ = k;
          return Status::kNotPositiveDefinite;
        }
      }
      forward_subst(s.L, W_);  // W = L^-1 S_bar
      if (k > 0) {
        s.P.noalias() -= W_.transpose().lazyProduct(W_);
        symmetrize(s.P);
      }
      s.K = W_;
      backward_subst(s.L, s.K);
      s.K = -s.K;
    }
    return Status::kOk;
  }

  /// Recomputes the affine terms p_k, k_k of stages k_top..0 from the current gradient terms.
  /// With `step` set the problem is the Newton step's: the gradient is the lin_* terms alone
  /// (no q, r) and the dynamics are homogeneous (no b).
  void backward(const Problem& qp, int k_top, bool step = false) noexcept {
    const Scalar data = step ? Scalar(0) : Scalar(1);
    if (k_top >= n_) {
      Stage& s = st_[static_cast<size_t>(n_)];
      const auto& d = qp[n_];
      s.p = data * d.q + s.lin_x;
      if constexpr (NG > 0) s.p.noalias() += d.C.transpose().lazyProduct(s.lin_g);
      k_top = n_ - 1;
    }
    for (int k = k_top; k >= 0; --k) {
      Stage& s = st_[static_cast<size_t>(k)];
      const auto& d = qp[k];
      e_ = data * s.Pb + st_[static_cast<size_t>(k + 1)].p;
      s.kff = data * d.r + s.lin_u;
      s.kff.noalias() += d.B.transpose().lazyProduct(e_);
      if constexpr (NG > 0) s.kff.noalias() += d.D.transpose().lazyProduct(s.lin_g);
      if (k > 0) {
        s.p = data * d.q + s.lin_x;
        s.p.noalias() += d.A.transpose().lazyProduct(e_);
        if constexpr (NG > 0) s.p.noalias() += d.C.transpose().lazyProduct(s.lin_g);
      }
      forward_subst(s.L, s.kff);
      backward_subst(s.L, s.kff);
      s.kff = -s.kff;
      if (k > 0) s.p.noalias() += s.G.transpose().lazyProduct(s.kff);
    }
  }

  /// Rolls x_0 = x0 .. x_{k_end}, u_0 .. u_{k_end-1} and pi_0 .. pi_{k_end-1} forward
  /// (homogeneous dynamics with `step`, see backward()).
  void forward(const Problem& qp, const Vec<Scalar, NX>& x0, int k_end, bool step = false) noexcept {
    st_[0].x = x0;
    for (int k = 0; k < k_end; ++k) {
      Stage& s = st_[static_cast<size_t>(k)];
      Stage& s1 = st_[static_cast<size_t>(k + 1)];
      const auto& d = qp[k];
      s.u = s.kff;
      s.u.noalias() += s.K.lazyProduct(s.x);
      if (step)
        s1.x.setZero();
      else
        s1.x = d.b;
      s1.x.noalias() += d.A.lazyProduct(s.x);
      s1.x.noalias() += d.B.lazyProduct(s.u);
      s.pi = s1.p;
      s.pi.noalias() += s1.P.lazyProduct(s1.x);
    }
  }

 private:
  int n_;
  std::vector<Stage> st_;
  int failed_ = -1;
  int max_regularizations_ = 0;
  int regularizations_ = 0;
  // Scratch (members so the hot loop allocates nothing and sizes stay fixed).
  Mat<Scalar, NX, NX> PA_;
  Mat<Scalar, NX, NU> PB_;
  Mat<Scalar, NU, NX> W_;
  Mat<Scalar, NU, NG> DW_;
  Mat<Scalar, NX, NG> CW_;
  Vec<Scalar, NX> e_;
};

}  // namespace gust::mpc::detail
