// Needs C++ exceptions (Ipopt's C++ interface and this backend's constructor throw).
// Reference backend for tests and benchmarks (compiled only with GUST_WITH_IPOPT, CMake target
// gust_ipopt): the MPC's discretised NLP (ocp.hpp) handed to Ipopt as it is — the same RK4
// shooting gaps (ShootingModel::step and its exact first derivatives), the same cost with the
// same DARE terminal weight, the same input box, and the cross-track slacks as explicit
// variables s ≥ 0. Ipopt is an interior-point method with its own globalisation, so agreement
// with gust's SQP at a tight tolerance checks the SQP's KKT point independently.
// The Hessian is either the Gauss–Newton matrix (the cost's exact Hessian; the constraint
// curvature is left out, which changes the path but not the KKT point) or Ipopt's L-BFGS.
// Double precision only. Allocates freely: it is never on a hot path.
#pragma once

#include "gust/core/exceptions.hpp"

#if defined(GUST_WITH_IPOPT)

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <cstddef>
#include <vector>

#include "gust/core/status.hpp"
#include "gust/mpc/config.hpp"
#include "gust/mpc/cost.hpp"
#include "gust/mpc/model.hpp"
#include "gust/mpc/ocp.hpp"

namespace gust::mpc {

enum class IpoptHessian { kGaussNewton, kLimitedMemory };

struct IpoptReferenceOptions {
  double tol = 1e-10;  ///< Ipopt's `tol` (scaled NLP error)
  int max_iter = 3000;
  IpoptHessian hessian = IpoptHessian::kGaussNewton;
  int print_level = 0;
};

template <int NG>
struct IpoptReferenceResult {
  explicit IpoptReferenceResult(int N) : solution(N) {}
  Status status = Status::kNotInitialized;  ///< kOk when Ipopt reports Solve_Succeeded
  int ipopt_status = 0;                     ///< Ipopt::ApplicationReturnStatus
  int iterations = 0;
  double objective = 0.0;
  OcpSolution<double, NG> solution;
};

namespace detail {

template <int NG>
class MpcTnlp final : public Ipopt::TNLP {
 public:
  using Index = Ipopt::Index;
  using Number = Ipopt::Number;
  using VecX = Vec<double, kNx>;
  using VecU = Vec<double, kNu>;

  MpcTnlp(const MpcConfig<double>& cfg, const ShootingModel<double>& model,
          const Mat<double, kNx, kNx>& P, const OcpData<double, NG>& data, const VecX& x0,
          const OcpSolution<double, NG>* guess, bool gauss_newton, IpoptReferenceResult<NG>& out)
      : cfg_(cfg), model_(model), P_(P), data_(data), x0_(x0), guess_(guess), gn_(gauss_newton),
        out_(out), N_(data.horizon()) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = num_vars();
    m = kNx * N_ + 2 * NG * N_;
    nnz_jac_g = N_ * kNx * (kNx + kNu + 1) + 2 * NG * N_ * 4;
    nnz_h_lag = gn_ ? N_ * (kNx + kNu) + kNx * (kNx + 1) / 2 + 2 * NG * N_ : 0;
    index_style = TNLP::C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    constexpr double inf = 2e19;
    std::fill(x_l, x_l + n, -inf);
    std::fill(x_u, x_u + n, inf);
    for (int i = 0; i < kNx; ++i) x_l[i] = x_u[i] = x0_(i);  // x_0 = x̂_0 (a fixed variable)
    const VecU lb = cfg_.u_lb(), ub = cfg_.u_ub();
    for (int k = 0; k < N_; ++k)
      for (int i = 0; i < kNu; ++i) {
        x_l[ui(k) + i] = lb(i);
        x_u[ui(k) + i] = ub(i);
      }
    for (int k = 1; k <= N_; ++k)
      for (int sd = 0; sd < 2; ++sd)
        for (int j = 0; j < NG; ++j) x_l[si(k, sd, j)] = 0.0;
    std::fill(g_l, g_l + kNx * N_, 0.0);
    std::fill(g_u, g_u + kNx * N_, 0.0);
    for (int k = 1; k <= N_; ++k)
      for (int sd = 0; sd < 2; ++sd)
        for (int j = 0; j < NG; ++j) {
          const int r = gi(k, sd, j);
          const auto& rows = data_.rows[static_cast<size_t>(k)];
          // side 0: C p + s_lb ≥ lo; side 1: C p − s_ub ≤ hi.
          g_l[r] = sd == 0 ? rows.lo(j) : -inf;
          g_u[r] = sd == 0 ? inf : rows.hi(j);
        }
    (void)m;
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number*, Number*, Index,
                          bool init_lambda, Number*) override {
    if (!init_x || init_z || init_lambda) return false;
    std::fill(x, x + n, 0.0);
    VecX xk = x0_;
    for (int k = 0; k <= N_; ++k) {
      if (guess_ != nullptr) xk = guess_->x[static_cast<size_t>(k)];
      if (k == 0) xk = x0_;
      for (int i = 0; i < kNx; ++i) x[xi(k) + i] = xk(i);
      if (k == N_) break;
      VecU uk = guess_ != nullptr ? guess_->u[static_cast<size_t>(k)] : data_.u_ref[static_cast<size_t>(k)];
      uk = uk.cwiseMax(cfg_.u_lb()).cwiseMin(cfg_.u_ub());
      for (int i = 0; i < kNu; ++i) x[ui(k) + i] = uk(i);
      if (guess_ == nullptr) xk = model_.step(xk, uk, data_.a_ext);
    }
    // Slacks: the smallest feasible ones for the starting positions.
    for (int k = 1; k <= N_ && NG > 0; ++k) {
      const auto& rows = data_.rows[static_cast<size_t>(k)];
      const Vec<double, 2> c = rows.C * Vec3<double>(x[xi(k)], x[xi(k) + 1], x[xi(k) + 2]);
      for (int j = 0; j < NG; ++j) {
        x[si(k, 0, j)] = std::max(0.0, rows.lo(j) - c(j)) + 1e-3;
        x[si(k, 1, j)] = std::max(0.0, c(j) - rows.hi(j)) + 1e-3;
      }
    }
    return true;
  }

  bool eval_f(Index, const Number* w, bool, Number& obj) override {
    obj = objective(w);
    return true;
  }

  bool eval_grad_f(Index n, const Number* w, bool, Number* g) override {
    std::fill(g, g + n, 0.0);
    const VecX q = cfg_.q_diag();
    for (int k = 0; k <= N_; ++k) {
      const VecX e = X(w, k) - data_.x_ref[static_cast<size_t>(k)];
      const VecX gx = k < N_ ? VecX(2.0 * q.cwiseProduct(e)) : VecX(2.0 * P_ * e);
      for (int i = 0; i < kNx; ++i) g[xi(k) + i] = gx(i);
      if (k == N_) break;
      const VecU eu = U(w, k) - data_.u_ref[static_cast<size_t>(k)];
      for (int i = 0; i < kNu; ++i) g[ui(k) + i] = 2.0 * cfg_.r_u(i) * eu(i);
    }
    for (int k = 1; k <= N_; ++k)
      for (int sd = 0; sd < 2; ++sd)
        for (int j = 0; j < NG; ++j)
          g[si(k, sd, j)] = cfg_.soft.w_lin + 2.0 * cfg_.soft.w_quad * w[si(k, sd, j)];
    return true;
  }

  bool eval_g(Index, const Number* w, bool, Index, Number* g) override {
    for (int k = 0; k < N_; ++k) {
      const VecX gap = model_.step(X(w, k), U(w, k), data_.a_ext) - X(w, k + 1);
      for (int i = 0; i < kNx; ++i) g[kNx * k + i] = gap(i);
    }
    // data_.rows is empty without the soft constraint, so it must not be touched for NG = 0.
    if constexpr (NG > 0) {
      for (int k = 1; k <= N_; ++k) {
        const auto& rows = data_.rows[static_cast<size_t>(k)];
        const Vec<double, 2> c = rows.C * X(w, k).template head<3>();
        for (int j = 0; j < NG; ++j) {
          g[gi(k, 0, j)] = c(j) + w[si(k, 0, j)];
          g[gi(k, 1, j)] = c(j) - w[si(k, 1, j)];
        }
      }
    }
    return true;
  }

  bool eval_jac_g(Index, const Number* w, bool, Index, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    int nz = 0;
    if (values == nullptr) {
      for (int k = 0; k < N_; ++k)
        for (int r = 0; r < kNx; ++r) {
          const int row = kNx * k + r;
          for (int c = 0; c < kNx + kNu; ++c) {
            iRow[nz] = row;
            jCol[nz++] = xi(k) + c;  // x_k then u_k are contiguous
          }
          iRow[nz] = row;
          jCol[nz++] = xi(k + 1) + r;
        }
      for (int k = 1; k <= N_; ++k)
        for (int sd = 0; sd < 2; ++sd)
          for (int j = 0; j < NG; ++j) {
            for (int c = 0; c < 3; ++c) {
              iRow[nz] = gi(k, sd, j);
              jCol[nz++] = xi(k) + c;
            }
            iRow[nz] = gi(k, sd, j);
            jCol[nz++] = si(k, sd, j);
          }
      return true;
    }
    for (int k = 0; k < N_; ++k) {
      VecX xn;
      Mat<double, kNx, kNx> A;
      Mat<double, kNx, kNu> B;
      model_.step(X(w, k), U(w, k), data_.a_ext, xn, A, B);
      for (int r = 0; r < kNx; ++r) {
        for (int c = 0; c < kNx; ++c) values[nz++] = A(r, c);
        for (int c = 0; c < kNu; ++c) values[nz++] = B(r, c);
        values[nz++] = -1.0;
      }
    }
    for (int k = 1; k <= N_; ++k)
      for (int sd = 0; sd < 2; ++sd)
        for (int j = 0; j < NG; ++j) {
          const auto& rows = data_.rows[static_cast<size_t>(k)];
          for (int c = 0; c < 3; ++c) values[nz++] = rows.C(j, c);
          values[nz++] = sd == 0 ? 1.0 : -1.0;
        }
    return true;
  }

  bool eval_h(Index, const Number*, bool, Number obj_factor, Index, const Number*, bool, Index,
              Index* iRow, Index* jCol, Number* values) override {
    if (!gn_) return false;
    int nz = 0;
    const VecX q = cfg_.q_diag();
    for (int k = 0; k < N_; ++k) {
      for (int i = 0; i < kNx; ++i) {
        if (values == nullptr) {
          iRow[nz] = jCol[nz] = xi(k) + i;
          ++nz;
        } else {
          values[nz++] = obj_factor * 2.0 * q(i);
        }
      }
      for (int i = 0; i < kNu; ++i) {
        if (values == nullptr) {
          iRow[nz] = jCol[nz] = ui(k) + i;
          ++nz;
        } else {
          values[nz++] = obj_factor * 2.0 * cfg_.r_u(i);
        }
      }
    }
    for (int r = 0; r < kNx; ++r)
      for (int c = 0; c <= r; ++c) {
        if (values == nullptr) {
          iRow[nz] = xi(N_) + r;
          jCol[nz++] = xi(N_) + c;
        } else {
          values[nz++] = obj_factor * 2.0 * P_(r, c);
        }
      }
    for (int k = 1; k <= N_; ++k)
      for (int sd = 0; sd < 2; ++sd)
        for (int j = 0; j < NG; ++j) {
          if (values == nullptr) {
            iRow[nz] = jCol[nz] = si(k, sd, j);
            ++nz;
          } else {
            values[nz++] = obj_factor * 2.0 * cfg_.soft.w_quad;
          }
        }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index, const Number* w, const Number*, const Number*,
                         Index, const Number*, const Number*, Number obj_value,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    out_.objective = obj_value;
    for (int k = 0; k <= N_; ++k) {
      out_.solution.x[static_cast<size_t>(k)] = X(w, k);
      if (k < N_) out_.solution.u[static_cast<size_t>(k)] = U(w, k);
      if (k >= 1)
        for (int j = 0; j < NG; ++j) {
          out_.solution.s_lb[static_cast<size_t>(k)](j) = w[si(k, 0, j)];
          out_.solution.s_ub[static_cast<size_t>(k)](j) = w[si(k, 1, j)];
        }
    }
  }

 private:
  int num_vars() const { return (kNx + kNu) * N_ + kNx + 2 * NG * N_; }
  int xi(int k) const { return (kNx + kNu) * k; }
  int ui(int k) const { return (kNx + kNu) * k + kNx; }
  int si(int k, int sd, int j) const { return (kNx + kNu) * N_ + kNx + ((k - 1) * 2 + sd) * NG + j; }
  int gi(int k, int sd, int j) const { return kNx * N_ + ((k - 1) * 2 + sd) * NG + j; }
  VecX X(const Number* w, int k) const { return Eigen::Map<const VecX>(w + xi(k)); }
  VecU U(const Number* w, int k) const { return Eigen::Map<const VecU>(w + ui(k)); }

  double objective(const Number* w) const {
    double J = 0.0;
    const VecX q = cfg_.q_diag();
    for (int k = 0; k < N_; ++k) {
      const VecX e = X(w, k) - data_.x_ref[static_cast<size_t>(k)];
      const VecU eu = U(w, k) - data_.u_ref[static_cast<size_t>(k)];
      J += e.dot(q.cwiseProduct(e)) + eu.dot(cfg_.r_u.cwiseProduct(eu));
    }
    const VecX eN = X(w, N_) - data_.x_ref[static_cast<size_t>(N_)];
    J += eN.dot(P_ * eN);
    for (int k = 1; k <= N_; ++k)
      for (int sd = 0; sd < 2; ++sd)
        for (int j = 0; j < NG; ++j) {
          const double s = w[si(k, sd, j)];
          J += cfg_.soft.w_lin * s + cfg_.soft.w_quad * s * s;
        }
    return J;
  }

  const MpcConfig<double>& cfg_;
  const ShootingModel<double>& model_;
  const Mat<double, kNx, kNx>& P_;
  const OcpData<double, NG>& data_;
  VecX x0_;
  const OcpSolution<double, NG>* guess_;
  bool gn_;
  IpoptReferenceResult<NG>& out_;
  int N_;
};

}  // namespace detail

/// Solves the MPC's NLP with Ipopt. `cfg` must match the SQP's (it rebuilds the same model and
/// DARE terminal weight from it).
template <int NG>
class IpoptReference {
 public:
  explicit IpoptReference(const MpcConfig<double>& cfg, const IpoptReferenceOptions& opt = {})
      : cfg_(validated(cfg)), opt_(opt), model_(cfg_.model, cfg_.Ts) {
    const auto dare =
        terminal_weight_dare(model_, cfg_.q_diag(), cfg_.r_u, cfg_.dare_max_iter, cfg_.dare_tol);
    if (dare.status != Status::kOk) throw std::invalid_argument("mpc: terminal-weight DARE did not converge");
    P_ = dare.P;
  }

  const Mat<double, kNx, kNx>& terminal_weight() const noexcept { return P_; }

  /// Solves from x̂_0 = x0; `guess` (optional) is the starting point (else a forward simulation
  /// of the input references).
  IpoptReferenceResult<NG> solve(const OcpData<double, NG>& data, const Vec<double, kNx>& x0,
                                 const OcpSolution<double, NG>* guess = nullptr) const {
    IpoptReferenceResult<NG> out(data.horizon());
    Ipopt::SmartPtr<Ipopt::TNLP> nlp = new detail::MpcTnlp<NG>(
        cfg_, model_, P_, data, x0, guess, opt_.hessian == IpoptHessian::kGaussNewton, out);
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
    app->Options()->SetNumericValue("tol", opt_.tol);
    app->Options()->SetNumericValue("constr_viol_tol", opt_.tol);
    app->Options()->SetNumericValue("dual_inf_tol", opt_.tol);
    app->Options()->SetNumericValue("compl_inf_tol", opt_.tol);
    app->Options()->SetNumericValue("acceptable_tol", 10.0 * opt_.tol);
    app->Options()->SetIntegerValue("max_iter", opt_.max_iter);
    app->Options()->SetIntegerValue("print_level", opt_.print_level);
    app->Options()->SetStringValue("sb", "yes");
    app->Options()->SetStringValue("hessian_approximation",
                                   opt_.hessian == IpoptHessian::kGaussNewton ? "exact" : "limited-memory");
    if (app->Initialize() != Ipopt::Solve_Succeeded) {
      out.status = Status::kNotInitialized;
      return out;
    }
    const Ipopt::ApplicationReturnStatus st = app->OptimizeTNLP(nlp);
    out.ipopt_status = static_cast<int>(st);
    // "Acceptable" here means the scaled NLP error stayed below acceptable_tol = 10 tol.
    out.status = (st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level) ? Status::kOk
                 : st == Ipopt::Maximum_Iterations_Exceeded ? Status::kMaxIter
                 : st == Ipopt::Infeasible_Problem_Detected ? Status::kInfeasible
                                                            : Status::kQpFailure;
    if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics(); Ipopt::IsValid(stats))
      out.iterations = stats->IterationCount();
    return out;
  }

 private:
  MpcConfig<double> cfg_;
  IpoptReferenceOptions opt_;
  ShootingModel<double> model_;
  Mat<double, kNx, kNx> P_;
};

}  // namespace gust::mpc

#endif  // GUST_WITH_IPOPT
