// The structured QP solver against an independent dense reference on random structured QPs
// (stable and unstable dynamics, PD and PSD state costs, active / weakly active / duplicate /
// equal bounds, soft rows active and inactive, unbounded sides): both algorithms must satisfy
// the KKT conditions to 1e-9 (scaled, evaluated on the dense form by qp_test::dense_kkt, not
// by the solver's own evaluator) and reproduce the dense reference solution.
#include <catch2/catch.hpp>

#include <cstdio>
#include <random>
#include <string>

#include "gust/mpc/qp/qp.hpp"
#include "qp_test_support.hpp"

namespace {

constexpr int NX = 3;
constexpr int NU = 2;
constexpr int NG = 2;
using Qp = gust::mpc::OcpQp<double, NX, NU, NG>;
using Solver = gust::mpc::OcpQpSolver<double, NX, NU, NG>;
using Solution = gust::mpc::OcpQpSolution<double, NX, NU, NG>;
using Options = gust::mpc::QpOptions<double>;
using X = Eigen::Matrix<double, NX, 1>;

struct Family {
  const char* name;
  qp_test::GenConfig gen;
  bool degenerate;  // move inactive bounds onto the reference optimum (zero multipliers)
};

std::vector<Family> families() {
  std::vector<Family> f;
  qp_test::GenConfig base;
  {
    auto g = base;
    g.a_scale = 0.7;
    f.push_back({"stable", g, false});
  }
  {
    auto g = base;
    g.a_scale = 1.6;
    f.push_back({"unstable", g, false});
  }
  {
    auto g = base;
    g.psd_q = true;
    f.push_back({"psd_q", g, false});
  }
  {
    auto g = base;
    g.p_input_bound = 1.0;
    g.p_state_bound = 0.4;
    g.margin = 0.05;
    g.grad_scale = 20.0;
    f.push_back({"many_active", g, false});
  }
  {
    auto g = base;
    g.p_soft = 1.0;
    g.p_row_present = 1.0;
    g.p_state_bound = 0.0;
    g.margin = 0.02;
    f.push_back({"soft", g, false});
  }
  {
    auto g = base;
    g.p_duplicate_row = 1.0;
    g.p_equal_input = 0.25;
    g.p_zero_margin = 0.5;
    f.push_back({"duplicate_equal", g, false});
  }
  {
    auto g = base;
    g.p_input_bound = 0.0;
    g.p_state_bound = 0.0;
    g.p_row_present = 0.0;
    f.push_back({"unconstrained", g, false});
  }
  {
    auto g = base;
    f.push_back({"weakly_active", g, true});
  }
  return f;
}

double rel_diff(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).lpNorm<Eigen::Infinity>() / (1.0 + b.lpNorm<Eigen::Infinity>());
}

Options tight_options(gust::mpc::QpAlgorithm alg) {
  Options o;
  o.algorithm = alg;
  o.tol_stat = o.tol_eq = o.tol_ineq = o.tol_comp = 1e-10;
  o.max_iter_ipm = 100;
  o.max_iter_active_set = 60;
  o.max_iter_alm = 100;
  o.warm_start = false;
  return o;
}

}  // namespace

TEST_CASE("QP: random structured QPs match a dense reference, both algorithms", "[qp]") {
  std::mt19937 rng(20261215);
  const auto fams = families();
  int instances = 0, references = 0;
  double worst_kkt[2] = {0, 0}, worst_diff[2] = {0, 0};
  int soft_active = 0, bounds_active = 0, weak = 0;
  int polished = 0, fallbacks = 0, max_as_iter = 0, max_ipm_iter = 0, refinements = 0;
  for (int rep = 0; rep < 15; ++rep) {
    for (const auto& fam : fams) {
      const int N = 2 + (rep % 5);
      Qp qp(N);
      X x0;
      qp_test::random_qp(rng, fam.gen, qp, x0);
      auto L = qp_test::make_layout(qp);
      auto d = qp_test::make_dense(qp, x0, L);
      auto ref = qp_test::dense_solve(d);
      if (fam.degenerate && ref.exact) {
        weak += qp_test::make_degenerate(rng, qp, ref.z, L);
        L = qp_test::make_layout(qp);
        d = qp_test::make_dense(qp, x0, L);
        ref = qp_test::dense_solve(d);
      }
      ++instances;
      INFO("family " << fam.name << " rep " << rep << " N " << N);
      // Every instance is feasible (the generator builds the bounds around a trajectory), but
      // the dense reference cannot certify every one: when the feasible set is almost a single
      // point (many bounds at zero margin) its interior point iteration, which runs on bounds
      // relaxed by 1e-7, identifies no consistent active set. Those instances are checked on
      // the dense KKT conditions only and counted separately.
      const bool have_ref = ref.exact;
      if (have_ref) ++references;
      for (int i = 0; have_ref && i < d.G.rows(); ++i) {
        const bool act = std::abs(d.G.row(i).dot(ref.z) - d.f(i)) < 1e-9;
        if (act) ++bounds_active;
      }
      for (int k = 0; k <= N; ++k)
        for (int j = 0; j < NG; ++j)
          if (have_ref && qp[k].soft[static_cast<size_t>(j)]) {
            const int il = L.slack_lb[static_cast<size_t>(k * NG + j)];
            const int iu = L.slack_ub[static_cast<size_t>(k * NG + j)];
            if ((il >= 0 && ref.z(il) > 1e-9) || (iu >= 0 && ref.z(iu) > 1e-9)) ++soft_active;
          }
      for (int a = 0; a < 2; ++a) {
        const auto alg =
            a == 0 ? gust::mpc::QpAlgorithm::kInteriorPoint : gust::mpc::QpAlgorithm::kActiveSet;
        Solver solver(gust::mpc::QpDims<NX, NU, NG>{N}, tight_options(alg));
        Solution sol(N);
        const gust::Status st = solver.solve(qp, x0, sol);
        INFO("algorithm " << gust::mpc::to_string(alg) << " status " << gust::to_string(st)
                          << " fallback " << sol.stats.fallback << " polished "
                          << sol.stats.polished << " ipm it " << sol.stats.ipm_iterations
                          << " as it " << sol.stats.active_set_iterations);
        CHECK(st == gust::Status::kOk);
        const auto kkt = qp_test::dense_kkt(qp, x0, sol, L, d);
        INFO("kkt stat " << kkt.stat << " eq " << kkt.eq << " ineq " << kkt.ineq << " dual "
                         << kkt.dual << " comp " << kkt.comp);
        CHECK(kkt.worst() <= 1e-9);
        double diff = 0.0;
        if (have_ref) {
          const Eigen::VectorXd zs = qp_test::primal_of(sol, L);
          diff = rel_diff(zs, ref.z);
          const double obj_s = 0.5 * zs.dot(d.H * zs) + d.h.dot(zs);
          const double obj_r = 0.5 * ref.z.dot(d.H * ref.z) + d.h.dot(ref.z);
          INFO("primal difference to the dense reference " << diff << ", objective difference "
                                                           << obj_s - obj_r);
          CHECK(diff <= 1e-7);
          CHECK(std::abs(obj_s - obj_r) <= 1e-9 * (1.0 + std::abs(obj_r)));
        }
        polished += sol.stats.polished;
        fallbacks += sol.stats.fallback;
        refinements += sol.stats.refinements;
        if (a == 1 && !sol.stats.fallback)
          max_as_iter = std::max(max_as_iter, sol.stats.active_set_iterations);
        if (a == 0) max_ipm_iter = std::max(max_ipm_iter, sol.stats.ipm_iterations);
        worst_kkt[a] = std::max(worst_kkt[a], kkt.worst());
        worst_diff[a] = std::max(worst_diff[a], diff);
      }
    }
  }
  std::printf(
      "random QPs: %d instances (%d exact references), %d active inequality rows, %d active "
      "soft rows, %d weakly active bounds\n  interior point: worst KKT %.2e, worst |z - z_ref| "
      "%.2e\n  active set:     worst KKT %.2e, worst |z - z_ref| %.2e\n",
      instances, references, bounds_active, soft_active, weak, worst_kkt[0], worst_diff[0],
      worst_kkt[1], worst_diff[1]);
  std::printf(
      "  interior point: %d of %d polished, at most %d iterations; active set (cold): %d "
      "fallbacks, at most %d working sets; %d refinement steps in all\n",
      polished, instances, max_ipm_iter, fallbacks, max_as_iter, refinements);
  CHECK(references >= 100);
  CHECK(soft_active > 0);
  CHECK(weak > 0);
}
