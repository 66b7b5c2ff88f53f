// The structured QP solver against an independent dense reference on random structured QPs
// (stable and unstable dynamics, PD and PSD state costs, active / weakly active / duplicate /
// equal bounds, soft rows active and inactive, unbounded sides): both algorithms must satisfy
// the KKT conditions to 1e-9 (scaled, evaluated on the dense form by qp_test::dense_kkt, not
// by the solver's own evaluator) and reproduce the dense reference solution. On the same small
// random QPs (one solver type for the file): infeasible and non-finite data give a clear status
// and a NaN-free solution and leave the solver usable; data the QP never reads is not checked;
// negative penalties, invalid options and dims are rejected.
#include <catch2/catch.hpp>

#include <cstdio>
#include <limits>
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

namespace {

// The robustness cases below share the solver type of the comparison above.
constexpr int kNx = NX, kNu = NU, kNg = NG;
using gust::Status;
using gust::mpc::QpAlgorithm;
constexpr double kNanValue = std::numeric_limits<double>::quiet_NaN();

Options options_for(QpAlgorithm a) {
  Options o;
  o.algorithm = a;
  return o;
}

// A random, feasible test instance (fixed seed per call site).
void make_instance(unsigned seed, Qp& qp, X& x0) {
  std::mt19937 rng(seed);
  qp_test::GenConfig g;
  qp_test::random_qp(rng, g, qp, x0);
}

}  // namespace

TEST_CASE("QP: infeasible problems report kInfeasible with a finite solution", "[qp]") {
  for (auto alg : {QpAlgorithm::kInteriorPoint, QpAlgorithm::kActiveSet}) {
    INFO("algorithm " << gust::mpc::to_string(alg));
    Solver solver(gust::mpc::QpDims<kNx, kNu, kNg>{4}, options_for(alg));
    Solution sol(4);
    Qp qp(4);
    X x0;
    SECTION("crossed bounds") {
      make_instance(1, qp, x0);
      qp[2].u_lb(0) = 1.0;
      qp[2].u_ub(0) = 0.0;
      CHECK(solver.solve(qp, x0, sol) == Status::kInfeasible);
      CHECK(sol.all_finite());
    }
    SECTION("bounds that the dynamics cannot meet") {
      // x_1 = A x0 + B u0 + b with |u0| <= 1 cannot reach a state bound far away.
      make_instance(2, qp, x0);
      qp[0].u_lb.setConstant(-1.0);
      qp[0].u_ub.setConstant(1.0);
      const double reach = (qp[0].A * x0 + qp[0].b).cwiseAbs().maxCoeff() +
                           qp[0].B.cwiseAbs().rowwise().sum().maxCoeff();
      qp[1].x_lb(0) = reach + 10.0;
      const Status st = solver.solve(qp, x0, sol);
      INFO("status " << gust::to_string(st));
      CHECK(st == Status::kInfeasible);
      CHECK(sol.all_finite());
    }
    // The solver is usable for the next (feasible) problem.
    Qp good(4);
    X g0;
    make_instance(3, good, g0);
    CHECK(solver.solve(good, g0, sol) == Status::kOk);
    CHECK(sol.stats.res_stat <= solver.options().tol_stat);
  }
}

TEST_CASE("QP: non-finite data report kNanInput, the solution stays finite", "[qp]") {
  for (auto alg : {QpAlgorithm::kInteriorPoint, QpAlgorithm::kActiveSet}) {
    INFO("algorithm " << gust::mpc::to_string(alg));
    Solver solver(gust::mpc::QpDims<kNx, kNu, kNg>{5}, options_for(alg));
    Solution sol(5);
    Qp qp(5);
    X x0;
    make_instance(4, qp, x0);
    REQUIRE(solver.solve(qp, x0, sol) == Status::kOk);
    const int where = GENERATE(0, 1, 2, 3, 4, 5, 6);
    Qp bad = qp;
    X bx0 = x0;
    switch (where) {
      case 0: bad[1].Q(0, 1) = kNanValue; break;
      case 1: bad[2].A(2, 0) = std::numeric_limits<double>::infinity(); break;
      case 2: bad[0].r(1) = kNanValue; break;
      case 3: bad[3].u_lb(0) = kNanValue; break;
      case 4: bad[5].C(1, 2) = kNanValue; break;
      case 5: bx0(1) = kNanValue; break;
      case 6: bad[4].soft[0] = true, bad[4].z_ub(0) = kNanValue; break;
    }
    INFO("case " << where);
    CHECK(solver.solve(bad, bx0, sol) == Status::kNanInput);
    CHECK(sol.all_finite());
    CHECK(sol.stats.status == Status::kNanInput);
    // Usable afterwards, and the same answer as before.
    CHECK(solver.solve(qp, x0, sol) == Status::kOk);
    CHECK(sol.stats.res_comp <= solver.options().tol_comp);
  }
}

// Found by tests/fuzz/fuzz_qp.cpp: rejected data (a NaN, crossed bounds, a NaN x0) returned
// u = 0 even where the input box excludes 0; the solution's inputs now sit within every
// consistent input bound whatever the status.
TEST_CASE("QP: rejected data still return inputs within their consistent bounds", "[qp]") {
  for (auto alg : {QpAlgorithm::kInteriorPoint, QpAlgorithm::kActiveSet}) {
    INFO("algorithm " << gust::mpc::to_string(alg));
    Solver solver(gust::mpc::QpDims<kNx, kNu, kNg>{4}, options_for(alg));
    Solution sol(4);
    Qp qp(4);
    X x0;
    make_instance(6, qp, x0);
    for (int k = 0; k < 4; ++k) {
      qp[k].u_lb.setConstant(2.2);
      qp[k].u_ub.setConstant(9.3);
    }
    const int where = GENERATE(0, 1, 2, 3, 4);
    constexpr double inf = std::numeric_limits<double>::infinity();
    Status expected = Status::kNanInput;
    switch (where) {
      case 0: qp[1].Q(0, 0) = kNanValue; break;
      case 1: qp[2].u_lb(1) = 10.0, expected = Status::kInfeasible; break;  // crossed: [10, 9.3]
      case 2: x0(0) = kNanValue; break;
      // No finite value within [+inf, +inf] (nor x <= -inf): infeasible, and no input is
      // ever moved to infinity (the fuzzer's second finding, on the fix of the first).
      case 3: qp[2].u_lb(1) = qp[2].u_ub(1) = inf, expected = Status::kInfeasible; break;
      case 4: qp[0].Q(0, 0) = kNanValue, qp[3].x_ub(1) = -inf; break;
    }
    INFO("case " << where);
    CHECK(solver.solve(qp, x0, sol) == expected);
    CHECK(sol.all_finite());
    for (int k = 0; k < 4; ++k)
      for (int i = 0; i < kNu; ++i) {
        const double lb = qp[k].u_lb(i), ub = qp[k].u_ub(i);
        if (!(lb <= ub) || lb == inf || ub == -inf) continue;  // no finite value inside
        INFO("u[" << k << "](" << i << ") = " << sol.u[static_cast<std::size_t>(k)](i));
        CHECK(sol.u[static_cast<std::size_t>(k)](i) >= qp[k].u_lb(i));
        CHECK(sol.u[static_cast<std::size_t>(k)](i) <= qp[k].u_ub(i));
      }
  }
}

namespace {

// A decoded fuzz problem (N = 1, NG = 1) solved as its options byte 0x10 did: active set, IPM
// fallback and polish on, no warm start, residual check off; the solution must be finite.
gust::mpc::OcpQpSolution<double, 3, 2, 1> solve_decoded_without_residual_check(
    const gust::mpc::OcpQp<double, 3, 2, 1>& qp, const Eigen::Matrix<double, 3, 1>& x0) {
  Options o;
  o.warm_start = false;
  o.compute_residuals = false;
  gust::mpc::OcpQpSolver<double, 3, 2, 1> solver(gust::mpc::QpDims<3, 2, 1>{1}, o);
  gust::mpc::OcpQpSolution<double, 3, 2, 1> sol(1);
  const Status st = solver.solve(qp, x0, sol);
  INFO("status " << gust::to_string(st) << ", u0 = " << sol.u[0].transpose());
  CHECK(sol.all_finite());
  return sol;
}

}  // namespace

// Found by tests/fuzz/fuzz_qp.cpp (decoded with -DGUST_FUZZ_DUMP): dynamics with a -DBL_MAX
// and a 2e182 entry make the active-set iterate NaN, and its refinement's max norm dropped the
// NaN (std::max), so the solver returned kOk with u = NaN (residual check off). Now a NaN
// residual fails the refinement: a finite solution whose inputs are within their bounds.
TEST_CASE("QP: a NaN iterate is never reported as kOk", "[qp]") {
  using Qp1 = gust::mpc::OcpQp<double, 3, 2, 1>;
  Qp1 qp(1);
  Eigen::Matrix<double, 3, 1> x0;
  for (int k = 0; k <= 1; ++k) {
    qp[k].x_ub.setZero();
    qp[k].u_ub.setZero();
  }
  qp[0].g_ub.setZero();
  qp[0].Q << 1.3726868966983854, 0.20970926317386329, -0.76301298290491104, 0.20970926317386329, 1.1779480688197761, 0.3988224845379591, -0.76301298290491104, 0.3988224845379591, 1.3697970823774337;
  qp[0].R << 1.3625722692737579, -0.47643372416496277, -0.47643372416496277, 0.420417384935379;
  qp[0].q << -0.203857421875, -0.711669921875, 2.218017578125;
  qp[0].r << 0.343017578125, 0.538330078125;
  qp[0].A << 0.85651855468750004, 0.169921875, 0.170379638671875, 0.16954650878906249, 1.169189453125, 0.17031555175781249, -1.7976931348623157e+308, 0.1190185546875, 2.0008278017521842e+182;
  qp[0].B << 0.037353515625, -0.915771484375, 0.61151123046875, 0.570068359375, -0.934661865234375, 0;
  qp[0].b << 0, 0, -0.4650115966796875;
  qp[0].x_ub << 0, 0, 0;
  qp[0].u_ub << 0, 0;
  qp[1].Q << 9.9999999999999995e-07, 0, 0, 0, 0.22629910869693756, 0.44556976854801178, 0, 0.44556976854801178, 1.0956309751996993;
  qp[1].R << 2.1695895956287385, -0.72340056300163269, -0.72340056300163269, 0.56589277250862124;
  qp[1].q << -1.610107421875, 1.280517578125, -1.531982421875;
  qp[1].r << 1.085205078125, 2.139892578125;
  qp[1].A << 0.81198730468750002, -0.28645019531249999, -0.2742919921875, 0.18345336914062499, 1.1710205078125, -0.28039855957031251, 0, 0, 0;
  qp[1].b << 0, -0.4686279296875, 0;
  qp[1].x_ub << 0, 0, 0;
  qp[1].u_ub << 0, 0;
  qp[1].C << 0.999969482421875, 0.999969482421875, 0.999969482421875;
  qp[1].D << 0.999969482421875, 0.999969482421875;
  qp[1].g_lb << 9.99969482421875;
  qp[1].g_ub << 9.99969482421875;
  qp[1].soft[0] = true;
  qp[1].Z_lb << 10.99969482421875;
  qp[1].Z_ub << 10.99969482421875;
  qp[1].z_lb << 19.99969482421875;
  qp[1].z_ub << 19.99969482421875;
  x0 << 1.99993896484375, 1.99993896484375, -1.87451171875;
  const auto sol = solve_decoded_without_residual_check(qp, x0);
  CHECK(sol.u[0](0) <= 0.0);
  CHECK(sol.u[0](1) <= 0.0);
}

// Found by tests/fuzz/fuzz_qp.cpp: with the residual check off, the active set's kOk (which
// certifies stationarity only) returned u0 = -5.7e8 for the bounds [0.21, 1.68] on dynamics with
// a -8.5e38 entry. Without the residual check the solver now checks the input box of a kOk
// point itself, and a point outside it is reported (kMaxIter) and projected.
TEST_CASE("QP: without the residual check a kOk point is within its input box", "[qp]") {
  using Qp1 = gust::mpc::OcpQp<double, 3, 2, 1>;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  Qp1 qp(1);
  Eigen::Matrix<double, 3, 1> x0;
  qp[0].Q << 1.3726868966983854, -0.12054453045129776, -0.20108252391219139, -0.12054453045129776, 0.54328760666942599, 0.046362582594156265, -0.20108252391219139, 0.046362582594156265, 1.7788094754720329;
  qp[0].S << 0, 0, 0, 0, 0, 0;
  qp[0].R << 1.7272479857707619, 0.72664385288953781, 0.72664385288953781, 1.7233299817813783;
  qp[0].q << 2.838592529296875, -4.617919921875, 4.36309814453125;
  qp[0].r << -4.822540283203125, 2.816619873046875;
  qp[0].A << 1.170196533203125, 0.169097900390625, 0.16884155273437498, 0.17063598632812499, 1.1705810546875, 0.16966552734374998, 0.16945495605468749, -8.5136195322684168e+38, 1.1690155029296876;
  qp[0].B << 0.5634765625, 0.56549072265625, 0.000152587890625, 0.395416259765625, -0.315338134765625, -0.61981201171875;
  qp[0].b << 0.1700897216796875, -0.40228271484375, -0.462127685546875;
  qp[0].x_lb << -kInf, -kInf, -kInf;
  qp[0].x_ub << 1.566741943359375, 0.795166015625, 0.3009033203125;
  qp[0].u_lb << -kInf, 0.2109375;
  qp[0].u_ub << 1.56280517578125, 1.67626953125;
  qp[0].C << 0, 0, 0;
  qp[0].D << 0, 0;
  qp[0].g_lb << -kInf;
  qp[0].g_ub << 0;
  qp[0].soft[0] = false;
  qp[0].Z_lb << 0;
  qp[0].Z_ub << 0;
  qp[0].z_lb << 0;
  qp[0].z_ub << 0;
  qp[1].Q << 9.9999999999999995e-07, 0, 0, 0, 9.9999999999999995e-07, 0, 0, 0, 9.9999999999999995e-07;
  qp[1].S << 0, 0, 0, 0, 0, 0;
  qp[1].R << 9.9999999999999995e-07, 0, 0, 9.9999999999999995e-07;
  qp[1].q << 0, 0, 0;
  qp[1].r << 0, 0;
  qp[1].A << 0, 0, 0, 0, 1.2854248046875001, 0.1893310546875, -0.20676269531249999, -0.038012695312499997, 1.2807373046874999;
  qp[1].B << -0.243896484375, -0.884521484375, -0.782958984375, -0.322021484375, 0.256103515625, -0.306396484375;
  qp[1].b << 0.1085205078125, 0.2139892578125, -0.3133544921875;
  qp[1].x_lb << -kInf, -kInf, -kInf;
  qp[1].x_ub << kInf, 1.0000000000000001e+300, 1.799652099609375;
  qp[1].u_lb << -kInf, -2.140625;
  qp[1].u_ub << 1.563446044921875, 1.57470703125;
  qp[1].C << 0.762359619140625, -0.53125, 0.043670654296875;
  qp[1].D << 0.512664794921875, -0.86309814453125;
  qp[1].g_lb << -kInf;
  qp[1].g_ub << 1.566925048828125;
  qp[1].soft[0] = false;
  qp[1].Z_lb << 0;
  qp[1].Z_ub << 0;
  qp[1].z_lb << 0;
  qp[1].z_ub << 0;
  x0 << 0.19970703125, 0.80908203125, -0.30029296875;
  const auto sol = solve_decoded_without_residual_check(qp, x0);
  CHECK(sol.u[0](0) <= qp[0].u_ub(0));
  CHECK(sol.u[0](1) >= qp[0].u_lb(1));
  CHECK(sol.u[0](1) <= qp[0].u_ub(1));
}

// Found by tests/fuzz/fuzz_qp.cpp: with the residual check off, an active-set kOk was taken as
// finite without looking, and its states were not. Without the residual check the solution is
// now checked (and a refused one zeroed), so whatever the status the solution is finite.
TEST_CASE("QP: without the residual check a kOk solution is checked for finiteness", "[qp]") {
  using Qp1 = gust::mpc::OcpQp<double, 3, 2, 1>;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  Qp1 qp(1);
  Eigen::Matrix<double, 3, 1> x0;
  qp[0].Q << 1.1513641574343889, 0.151363157434389, 0, 0.151363157434389, 1.1513641574343889, 0, 0, 0, 9.9999999999999995e-07;
  qp[0].S << 0, 0, 0, 0, 0, 0;
  qp[0].R << 9.9999999999999995e-07, 0, 0, 9.9999999999999995e-07;
  qp[0].q << -0, -0, -0;
  qp[0].r << -0, -0;
  qp[0].A << -0, -0, -0, -0, 1.1376403808593749, 0.13764038085937499, 0.13764038085937499, 0.13764038085937499, 1.0411712646484375;
  qp[0].B << 0.137237548828125, 0.137237548828125, -0.38873291015625, -0.8465576171875, -0.201263427734375, 0.567108154296875;
  qp[0].b << 0.2914276123046875, -0.1683502197265625, 0.4830474853515625;
  qp[0].x_lb << -0, -0, -0;
  qp[0].x_ub << kInf, kInf, kInf;
  qp[0].u_lb << -0, -0;
  qp[0].u_ub << kInf, kInf;
  qp[0].C << -0, -0, -0;
  qp[0].D << -0, -0;
  qp[0].g_lb << 1.7976931348623157e+308;
  qp[0].g_ub << kInf;
  qp[0].soft[0] = true;
  qp[0].Z_lb << -0;
  qp[0].Z_ub << -0;
  qp[0].z_lb << -0;
  qp[0].z_ub << -0;
  qp[1].Q << 9.9999999999999995e-07, 0, 0, 0, 9.9999999999999995e-07, 0, 0, 0, 9.9999999999999995e-07;
  qp[1].S << 0, 0, 0, 0, 0, 0;
  qp[1].R << 9.9999999999999995e-07, 0, 0, 9.9999999999999995e-07;
  qp[1].q << -0, -0, -0;
  qp[1].r << -0, -0;
  qp[1].A << -0, -0, -0, -0, 0.71647033691406259, -0, 0.18986206054687499, 0.17054443359374999, 1.1816497802734376;
  qp[1].B << 0.67401123046875, -0.203155517578125, 0.999969482421875, 0.137237548828125, 0.137237548828125, -0;
  qp[1].b << -0, -0, -0.4725494384765625;
  qp[1].x_lb << -0.86602783203125, -0.862762451171875, -0.862762451171875;
  qp[1].x_ub << kInf, kInf, kInf;
  qp[1].u_lb << -0.862762451171875, -0.862762451171875;
  qp[1].u_ub << kInf, kInf;
  qp[1].C << 0.137237548828125, 0.137237548828125, 0.137237548828125;
  qp[1].D << 0.137237548828125, 0.137237548828125;
  qp[1].g_lb << -0.862762451171875;
  qp[1].g_ub << kInf;
  qp[1].soft[0] = true;
  qp[1].Z_lb << 2.37237548828125;
  qp[1].Z_ub << 2.37237548828125;
  qp[1].z_lb << 0.54901123046875;
  qp[1].z_ub << 14.5880126953125;
  x0 << 0.9176025390625, 0.9176025390625, 0.9176025390625;
  Options o;  // options byte 0x72 of the fuzz input
  o.warm_start = true;
  o.compute_residuals = false;
  o.max_iter_active_set = 3;
  o.max_iter_ipm = 9;
  o.max_iter_alm = 2;
  o.max_refinement = 3;
  gust::mpc::OcpQpSolver<double, 3, 2, 1> solver(gust::mpc::QpDims<3, 2, 1>{1}, o);
  gust::mpc::OcpQpSolution<double, 3, 2, 1> sol(1);
  Status st = solver.solve(qp, x0, sol);
  INFO("first solve: " << gust::to_string(st));
  CHECK(sol.all_finite());
  solver.shift_warm_start();
  st = solver.solve(qp, x0, sol);
  INFO("shifted warm start: " << gust::to_string(st));
  CHECK(sol.all_finite());
}

// Found by tests/fuzz/fuzz_qp.cpp: a kOk whose slack was +inf. A soft row far outside its
// bound with a zero penalty has a finite optimal slack (here 1.8e308), but rho a overflowed
// in the slack's formula, and the slacks are not part of the residual that certifies a kOk.
TEST_CASE("QP: a soft row far outside its bound gives a finite slack", "[qp]") {
  using Qp1 = gust::mpc::OcpQp<double, 3, 2, 1>;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (const double Z : {0.0, 1.0}) {
    Qp1 qp(1);
    for (int k = 0; k <= 1; ++k) {
      qp[k].Q.setIdentity();
      qp[k].R.setIdentity();
      qp[k].A.setIdentity();
      qp[k].B.setConstant(0.1);
      qp[k].u_lb.setConstant(-1.0);
      qp[k].u_ub.setConstant(1.0);
      qp[k].C.setZero();
      qp[k].D.setZero();
    }
    qp[1].g_lb << std::numeric_limits<double>::max();  // 0 >= 1.8e308, softly
    qp[1].g_ub << kInf;
    qp[1].soft[0] = true;
    qp[1].Z_lb << Z;
    qp[1].Z_ub << Z;
    qp[1].z_lb << 0.0;
    qp[1].z_ub << 0.0;
    Eigen::Matrix<double, 3, 1> x0(0.5, -0.5, 0.2);
    for (const auto algorithm : {gust::mpc::QpAlgorithm::kActiveSet, gust::mpc::QpAlgorithm::kInteriorPoint}) {
      Options o;
      o.algorithm = algorithm;
      gust::mpc::OcpQpSolver<double, 3, 2, 1> solver(gust::mpc::QpDims<3, 2, 1>{1}, o);
      gust::mpc::OcpQpSolution<double, 3, 2, 1> sol(1);
      const Status st = solver.solve(qp, x0, sol);
      INFO("Z = " << Z << ", algorithm " << int(algorithm) << ": " << gust::to_string(st) << ", slack "
                  << sol.s_lb[1](0));
      CHECK(sol.all_finite());
      if (st == Status::kOk && Z == 0.0) CHECK(sol.s_lb[1](0) == Approx(std::numeric_limits<double>::max()));
    }
  }
}

TEST_CASE("QP: data the QP never reads is not checked", "[qp]") {
  Solver solver(gust::mpc::QpDims<kNx, kNu, kNg>{3});
  Solution sol(3);
  Qp qp(3);
  X x0;
  make_instance(5, qp, x0);
  qp[3].A(0, 0) = kNanValue;  // no dynamics after the last stage
  qp[3].R(0, 0) = kNanValue;  // no input at stage N
  qp[0].x_lb(0) = kNanValue;  // x_0 is a parameter
  CHECK(solver.solve(qp, x0, sol) == Status::kOk);
}

TEST_CASE("QP: negative slack penalties are invalid arguments", "[qp]") {
  Solver solver(gust::mpc::QpDims<kNx, kNu, kNg>{3});
  Solution sol(3);
  Qp qp(3);
  X x0;
  make_instance(6, qp, x0);
  qp[1].soft[0] = true;
  qp[1].Z_lb(0) = -1.0;
  CHECK(solver.solve(qp, x0, sol) == Status::kInvalidArgument);
  CHECK(sol.all_finite());
}

namespace {

// A solver built from invalid dims or options: not configured, says why, runs nothing.
void check_invalid_solver(const Solver& s, const char* field) {
  INFO("expected a message naming " << field << ", got: " << s.validation().c_str());
  CHECK_FALSE(s.configured());
  CHECK_THAT(std::string(s.validation().message()), Catch::Contains(field));
  CHECK(s.horizon() == 1);  // nothing sized from invalid dims
  Solver solver = s;
  Qp qp(3);
  X x0;
  make_instance(7, qp, x0);
  Solution sol(3);
  CHECK(solver.prepare(qp) == Status::kInvalidConfig);
  CHECK(solver.solve(x0, sol) == Status::kInvalidConfig);
  CHECK(solver.solve(qp, x0, sol) == Status::kInvalidConfig);
  CHECK(sol.stats.status == Status::kInvalidConfig);
  CHECK(sol.all_finite());
  CHECK(solver.set_options(Options{}) == Status::kInvalidConfig);
}

}  // namespace

TEST_CASE("QP: options and dims are validated", "[qp]") {
  Options o;
  o.tol_stat = -1.0;
  check_invalid_solver(Solver(gust::mpc::QpDims<kNx, kNu, kNg>{3}, o), "qp_options.tol_stat");
  check_invalid_solver(Solver(gust::mpc::QpDims<kNx, kNu, kNg>{0}), "qp_dims.N");
  CHECK(Solver::validate(gust::mpc::QpDims<kNx, kNu, kNg>{0}, Options{}).message() ==
        Solver(gust::mpc::QpDims<kNx, kNu, kNg>{0}).validation().message());
  // Problems from invalid dims: one stage pair, rejected by the solver.
  const Qp bad(0);
  CHECK_FALSE(bad.configured());
  CHECK_THAT(std::string(bad.validation().message()), Catch::Contains("qp_dims.N"));
  CHECK(bad.horizon() == 1);
  CHECK(gust::mpc::check_problem(bad) == Status::kInvalidConfig);
  Solver s(gust::mpc::QpDims<kNx, kNu, kNg>{3});
  CHECK(s.configured());
  CHECK(s.validation().ok());
  {
    Solver s1(gust::mpc::QpDims<kNx, kNu, kNg>{1});
    Solution sol1(1);
    X x0 = X::Zero();
    CHECK(s1.solve(bad, x0, sol1) == Status::kInvalidConfig);
    CHECK(sol1.all_finite());
  }
  CHECK(s.set_options(o) == Status::kInvalidArgument);
  o.max_refinement = -2;
  o.tol_stat = 1e-8;
  CHECK_FALSE(o.validate().ok());
}
