// Robustness and resource properties of the structured QP solver: infeasible and non-finite
// data give a clear status and a NaN-free solution and leave the solver usable; MPC-like
// (hover quadrotor) QPs with soft constraints solve cold and warm with both algorithms, within
// the working-set limit; no heap allocation per solve; workspace linear in N; float compiles.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

#include "gust/mpc/qp/qp.hpp"
#include "helpers/alloc_counter.hpp"
#include "hover_qp_model.hpp"
#include "qp_test_support.hpp"

// Every member of the public QP types compiles for float (microcontroller builds).
template class gust::mpc::OcpQp<float, 9, 3, 2>;
template class gust::mpc::OcpQpSolver<float, 9, 3, 2>;
template class gust::mpc::OcpQpSolver<float, 9, 3, 0>;
template struct gust::mpc::OcpQpSolution<float, 9, 3, 2>;
template class gust::mpc::KktEvaluator<float, 9, 3, 2>;
template class gust::mpc::OcpQpSolver<double, 9, 3, 0>;

namespace {

constexpr int kNx = 3, kNu = 2, kNg = 2;
using Qp = gust::mpc::OcpQp<double, kNx, kNu, kNg>;
using Solver = gust::mpc::OcpQpSolver<double, kNx, kNu, kNg>;
using Solution = gust::mpc::OcpQpSolution<double, kNx, kNu, kNg>;
using Options = gust::mpc::QpOptions<double>;
using X = Eigen::Matrix<double, kNx, 1>;
using gust::Status;
using gust::mpc::QpAlgorithm;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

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
      case 0: bad[1].Q(0, 1) = kNan; break;
      case 1: bad[2].A(2, 0) = std::numeric_limits<double>::infinity(); break;
      case 2: bad[0].r(1) = kNan; break;
      case 3: bad[3].u_lb(0) = kNan; break;
      case 4: bad[5].C(1, 2) = kNan; break;
      case 5: bx0(1) = kNan; break;
      case 6: bad[4].soft[0] = true, bad[4].z_ub(0) = kNan; break;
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

TEST_CASE("QP: data the QP never reads is not checked", "[qp]") {
  Solver solver(gust::mpc::QpDims<kNx, kNu, kNg>{3});
  Solution sol(3);
  Qp qp(3);
  X x0;
  make_instance(5, qp, x0);
  qp[3].A(0, 0) = kNan;  // no dynamics after the last stage
  qp[3].R(0, 0) = kNan;  // no input at stage N
  qp[0].x_lb(0) = kNan;  // x_0 is a parameter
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

namespace {

// Closed loop of the linear hover model under the QP controller (RTI-like: shifted warm
// start, prepare then solve); returns the largest number of working sets and checks status.
template <int NG_>
void hover_loop(QpAlgorithm alg, int N, int steps, bool warm, int& max_ws, int& fallbacks,
                double& worst_kkt, int& not_ok) {
  qp_test::HoverQp<NG_> model;
  gust::mpc::OcpQp<double, 9, 3, NG_> qp(N);
  gust::mpc::QpOptions<double> o;
  o.algorithm = alg;
  o.warm_start = warm;
  gust::mpc::OcpQpSolver<double, 9, 3, NG_> solver(gust::mpc::QpDims<9, 3, NG_>{N}, o);
  gust::mpc::OcpQpSolution<double, 9, 3, NG_> sol(N);
  qp_test::Vec9 x = qp_test::Vec9::Zero();
  x(1) = 0.8;  // start outside the 0.3 m corridor: soft rows active from the start
  for (int i = 0; i < steps; ++i) {
    const double t = i * model.cfg.Ts;
    model.fill(qp, t);
    if (warm && i > 0) solver.shift_warm_start();
    solver.prepare(qp);
    const Status st = solver.solve(x, sol);
    if (st != Status::kOk) ++not_ok;
    max_ws = std::max(max_ws, sol.stats.active_set_iterations);
    fallbacks += sol.stats.fallback;
    worst_kkt = std::max({worst_kkt, sol.stats.res_stat, sol.stats.res_ineq, sol.stats.res_comp,
                          sol.stats.res_dual});
    x = model.step(x, sol.u[0], t);
  }
}

}  // namespace

TEST_CASE("QP: hover-quadrotor QPs with soft constraints, cold and warm", "[qp]") {
  for (auto alg : {QpAlgorithm::kActiveSet, QpAlgorithm::kInteriorPoint})
    for (bool warm : {false, true}) {
      int max_ws = 0, fallbacks = 0, not_ok = 0, max_ws0 = 0, fb0 = 0, nok0 = 0;
      double worst = 0, worst0 = 0;
      hover_loop<2>(alg, 20, 80, warm, max_ws, fallbacks, worst, not_ok);
      hover_loop<0>(alg, 20, 80, warm, max_ws0, fb0, worst0, nok0);
      std::printf(
          "hover QP loop (%s, %s): soft: %d not ok, %d fallbacks, at most %d working sets, "
          "worst residual %.1e; plain: %d not ok, %d fallbacks, at most %d working sets\n",
          gust::mpc::to_string(alg), warm ? "warm" : "cold", not_ok, fallbacks, max_ws, worst,
          nok0, fb0, max_ws0);
      CHECK(not_ok == 0);
      CHECK(nok0 == 0);
      CHECK(worst <= 1e-8);
      if (alg == QpAlgorithm::kActiveSet) {
        // The active set alone settles within the default limit (no fallback needed).
        CHECK(fallbacks == 0);
        CHECK(fb0 == 0);
        CHECK(max_ws <= Options{}.max_iter_active_set);
      }
    }
}

TEST_CASE("QP: no heap allocation in prepare/solve", "[qp]") {
  REQUIRE(gust_test::counting_operators_installed());
  for (auto alg : {QpAlgorithm::kActiveSet, QpAlgorithm::kInteriorPoint}) {
    const int N = 20;
    qp_test::HoverQp<2> model;
    gust::mpc::OcpQp<double, 9, 3, 2> qp(N);
    gust::mpc::QpOptions<double> o;
    o.algorithm = alg;
    gust::mpc::OcpQpSolver<double, 9, 3, 2> solver(gust::mpc::QpDims<9, 3, 2>{N}, o);
    gust::mpc::OcpQpSolution<double, 9, 3, 2> sol(N), guess(N);
    qp_test::Vec9 x = qp_test::Vec9::Zero();
    x(1) = 0.8;
    std::size_t allocations = 0;
    Status st = Status::kOk;
    for (int i = 0; i < 10; ++i) {
      model.fill(qp, 0.1 * i);
      gust_test::AllocationGuard guard;
      solver.shift_warm_start();
      solver.prepare(qp);
      st = gust::worst(st, solver.solve(x, sol));
      guess = sol;
      gust::mpc::shift(guess);
      solver.set_warm_start(guess);
      x = model.step(x, sol.u[0], 0.1 * i);
      allocations += guard.count();
    }
    // Failure paths too: NaN data and infeasible data.
    {
      gust_test::AllocationGuard guard;
      qp[3].Q(0, 0) = kNan;
      solver.solve(qp, x, sol);
      qp[3].Q(0, 0) = 1.0;
      qp[2].u_lb(0) = 5.0;
      qp[2].u_ub(0) = -5.0;
      solver.solve(qp, x, sol);
      allocations += guard.count();
    }
    INFO("algorithm " << gust::mpc::to_string(alg));
    CHECK(st == Status::kOk);
    CHECK(allocations == 0);
  }
}

TEST_CASE("QP: workspace grows linearly in N", "[qp]") {
  auto bytes = [](int N) {
    gust::mpc::OcpQpSolver<double, 9, 3, 2> s(gust::mpc::QpDims<9, 3, 2>{N});
    return static_cast<double>(s.workspace_bytes());
  };
  const double b10 = bytes(10), b20 = bytes(20), b40 = bytes(40), b80 = bytes(80);
  std::printf("QP workspace: N=10 %.0f B, 20 %.0f B, 40 %.0f B, 80 %.0f B\n", b10, b20, b40, b80);
  // Equal increments per 10 stages (affine in N), up to the constant part.
  const double per_stage = (b80 - b40) / 40.0;
  CHECK(per_stage > 0.0);
  CHECK((b20 - b10) / 10.0 == Approx(per_stage).epsilon(0.01));
  CHECK((b40 - b20) / 20.0 == Approx(per_stage).epsilon(0.01));
  CHECK(b10 - 10.0 * per_stage < 0.5 * b10);  // the constant part is not dominant
}

TEST_CASE("QP: float instantiation solves a hover QP", "[qp]") {
  using SolverF = gust::mpc::OcpQpSolver<float, 9, 3, 2>;
  const int N = 10;
  qp_test::HoverQp<2> model;
  gust::mpc::OcpQp<double, 9, 3, 2> qpd(N);
  model.fill(qpd, 3.0);
  gust::mpc::OcpQp<float, 9, 3, 2> qp(N);
  for (int k = 0; k <= N; ++k) {
    auto& s = qp[k];
    const auto& d = qpd[k];
    s.Q = d.Q.cast<float>(), s.S = d.S.cast<float>(), s.R = d.R.cast<float>();
    s.q = d.q.cast<float>(), s.r = d.r.cast<float>(), s.A = d.A.cast<float>();
    s.B = d.B.cast<float>(), s.b = d.b.cast<float>();
    s.u_lb = d.u_lb.cast<float>(), s.u_ub = d.u_ub.cast<float>();
    s.C = d.C.cast<float>(), s.D = d.D.cast<float>(), s.g_lb = d.g_lb.cast<float>();
    s.g_ub = d.g_ub.cast<float>(), s.soft = d.soft;
    s.Z_lb = d.Z_lb.cast<float>(), s.Z_ub = d.Z_ub.cast<float>();
    s.z_lb = d.z_lb.cast<float>(), s.z_ub = d.z_ub.cast<float>();
  }
  // Float tolerances relative to the data scale (the DARE terminal weight is ~1e3).
  gust::mpc::QpOptions<float> o;
  o.tol_stat = o.tol_comp = 1e-2f;
  o.tol_eq = o.tol_ineq = 1e-4f;
  SolverF solver(gust::mpc::QpDims<9, 3, 2>{N}, o);
  gust::mpc::OcpQpSolution<float, 9, 3, 2> sol(N);
  Eigen::Matrix<float, 9, 1> x0 = Eigen::Matrix<float, 9, 1>::Zero();
  x0(1) = 0.5f;
  const Status st = solver.solve(qp, x0, sol);
  INFO("status " << gust::to_string(st) << " stat " << sol.stats.res_stat << " comp "
                 << sol.stats.res_comp);
  CHECK(gust::is_ok(st));
  CHECK(sol.all_finite());
}

TEST_CASE("QP: the interior point fallback solves cold soft-constrained problems", "[qp]") {
  // An active-set limit of one working set forces the fallback on every call.
  const int N = 20;
  qp_test::HoverQp<2> model;
  gust::mpc::OcpQp<double, 9, 3, 2> qp(N);
  gust::mpc::QpOptions<double> o;
  o.max_iter_active_set = 1;
  o.warm_start = false;
  gust::mpc::OcpQpSolver<double, 9, 3, 2> solver(gust::mpc::QpDims<9, 3, 2>{N}, o);
  gust::mpc::OcpQpSolution<double, 9, 3, 2> sol(N);
  int fallbacks = 0, ok = 0;
  for (int i = 0; i < 20; ++i) {
    model.fill(qp, 0.5 * i);
    qp_test::Vec9 x = qp_test::Vec9::Zero();
    x(1) = 0.2 + 0.1 * i;  // from inside to far outside the corridor
    x(2) = -0.5;
    const Status st = solver.solve(qp, x, sol);
    fallbacks += sol.stats.fallback;
    ok += st == Status::kOk;
  }
  CHECK(fallbacks > 0);
  CHECK(ok == 20);
}
