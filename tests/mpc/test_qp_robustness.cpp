// The structured QP solver on MPC-sized problems (the hover quadrotor, NX = 9, NU = 3, with and
// without the soft corridor): cold and warm solves with both algorithms within the
// working-set limit, no heap allocation per solve (failure paths included), workspace linear
// in N, and the interior point fallback of the active set. (Infeasible and non-finite data:
// test_qp_random.cpp, on small random QPs.)
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <limits>

#include "gust/mpc/qp/qp.hpp"
#include "helpers/alloc_counter.hpp"
#include "hover_qp_model.hpp"

// Every member of the plain hover QP's solver compiles (float: test_mpc_float.cpp).
template class gust::mpc::OcpQpSolver<double, 9, 3, 0>;

namespace {

using gust::Status;
using gust::mpc::QpAlgorithm;
using Options = gust::mpc::QpOptions<double>;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

}  // namespace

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

TEST_CASE("QP: an active-set solver without fallback leaves the interior point unallocated", "[qp]") {
  const int N = 20;
  using Solver = gust::mpc::OcpQpSolver<double, 9, 3, 2>;
  Options lean;
  lean.fallback_to_ipm = false;
  Solver full(gust::mpc::QpDims<9, 3, 2>{N}), small(gust::mpc::QpDims<9, 3, 2>{N}, lean);
  std::printf("QP workspace at N = %d: %zu B with the interior point fallback, %zu B without\n", N,
              full.workspace_bytes(), small.workspace_bytes());
  CHECK(full.has_interior_point());
  CHECK_FALSE(small.has_interior_point());
  CHECK(static_cast<double>(small.workspace_bytes()) < 0.6 * static_cast<double>(full.workspace_bytes()));
  // Options that could run the interior point method are refused, and nothing changes.
  Options ipm = lean;
  ipm.fallback_to_ipm = true;
  CHECK(small.set_options(ipm) == Status::kInvalidArgument);
  ipm = lean;
  ipm.algorithm = QpAlgorithm::kInteriorPoint;
  CHECK(small.set_options(ipm) == Status::kInvalidArgument);
  CHECK_FALSE(small.options().fallback_to_ipm);
  CHECK(small.options().algorithm == QpAlgorithm::kActiveSet);
  Options tighter = lean;
  tighter.tol_stat = 1e-9;
  CHECK(small.set_options(tighter) == Status::kOk);
  CHECK(small.set_options(lean) == Status::kOk);
  // Where the active set converges, both solve the same QPs to the same point, warm-started
  // along the hover loop; and the lean one allocates nothing either.
  qp_test::HoverQp<2> model;
  gust::mpc::OcpQp<double, 9, 3, 2> qp(N);
  gust::mpc::OcpQpSolution<double, 9, 3, 2> a(N), b(N);
  qp_test::Vec9 x = qp_test::Vec9::Zero();
  x(1) = 0.8;
  std::size_t allocations = 0;
  for (int i = 0; i < 20; ++i) {
    model.fill(qp, 0.1 * i);
    const Status sa = full.solve(qp, x, a);
    gust_test::AllocationGuard guard;
    const Status sb = small.solve(qp, x, b);
    allocations += guard.count();
    REQUIRE(sa == Status::kOk);
    REQUIRE_FALSE(a.stats.fallback);
    CHECK(sb == Status::kOk);
    CHECK((a.u[0] - b.u[0]).cwiseAbs().maxCoeff() == 0.0);
    x = model.step(x, a.u[0], 0.1 * i);
    full.shift_warm_start();
    small.shift_warm_start();
  }
  CHECK(allocations == 0);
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
