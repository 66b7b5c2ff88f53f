// libFuzzer target: the structured QP solver gust::mpc::OcpQpSolver on small OCP QPs (NX = 3,
// NU = 2, NG = 1, N = 1..8, built per input). The bytes choose the algorithm and options and
// every datum of every stage: cost (either arbitrary or made PSD as L Lᵀ + εI), dynamics,
// bounds (finite, infinite, crossed, NaN), general rows hard or soft with their penalties, and
// x0; then a cold solve, a shifted warm-started solve and, sometimes, a solve with new data.
// Invariants after every solve, whatever the status: a valid status, a finite solution, and
// inputs within their bounds (to tol_ineq when kOk, exactly otherwise) whenever those bounds are consistent (lb ≤ ub, no NaN, some
// finite value between them).
// Run: tests/fuzz/run.sh qp.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fuzz_input.hpp"
#include "gust/mpc/qp/qp.hpp"

namespace {

constexpr int NX = 3, NU = 2, NG = 1;
using Qp = gust::mpc::OcpQp<double, NX, NU, NG>;
using Solver = gust::mpc::OcpQpSolver<double, NX, NU, NG>;
using Solution = gust::mpc::OcpQpSolution<double, NX, NU, NG>;

template <int R, int C>
void fill(gust_fuzz::Input& in, gust::Mat<double, R, C>& m, double center, double scale) {
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < C; ++j) m(i, j) = in.real(i == j ? center : 0.0, scale);
}

template <int R>
void fill_psd(gust_fuzz::Input& in, gust::Mat<double, R, R>& m, double scale) {
  gust::Mat<double, R, R> L;
  fill(in, L, 1.0, scale);
  m = L * L.transpose() + 1e-6 * gust::Mat<double, R, R>::Identity();
}

// A bound pair: mostly a box around 0, sometimes infinite, crossed or NaN.
template <int R>
void fill_bounds(gust_fuzz::Input& in, gust::Vec<double, R>& lb, gust::Vec<double, R>& ub) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  for (int i = 0; i < R; ++i) {
    const std::uint8_t sel = in.byte();
    switch (sel % 6) {
      case 0: lb(i) = -inf, ub(i) = inf; break;
      case 1: lb(i) = in.real(-1.0, 1.0), ub(i) = inf; break;
      case 2: lb(i) = -inf, ub(i) = in.real(1.0, 1.0); break;
      case 3: lb(i) = in.real(0.0, 10.0), ub(i) = in.real(0.0, 10.0); break;  // anything
      default: {
        const double c = in.real(0.0, 1.0), w = std::abs(in.real(1.0, 1.0));
        lb(i) = c - w, ub(i) = c + w;
      }
    }
  }
}

void fill_problem(gust_fuzz::Input& in, Qp& qp) {
  const bool convex = in.byte() % 4 != 0;
  for (int k = 0; k <= qp.horizon(); ++k) {
    auto& s = qp[k];
    if (convex) {
      fill_psd(in, s.Q, 0.5);
      fill_psd(in, s.R, 0.5);
      s.S.setZero();
    } else {
      fill(in, s.Q, 1.0, 2.0);
      fill(in, s.R, 1.0, 2.0);
      fill(in, s.S, 0.0, 0.5);
    }
    for (int i = 0; i < NX; ++i) s.q(i) = in.real(0.0, 5.0);
    for (int i = 0; i < NU; ++i) s.r(i) = in.real(0.0, 5.0);
    fill(in, s.A, 1.0, 0.3);
    fill(in, s.B, 0.0, 1.0);
    for (int i = 0; i < NX; ++i) s.b(i) = in.real(0.0, 0.5);
    fill_bounds(in, s.x_lb, s.x_ub);
    fill_bounds(in, s.u_lb, s.u_ub);
    fill(in, s.C, 0.0, 1.0);
    fill(in, s.D, 0.0, 1.0);
    fill_bounds(in, s.g_lb, s.g_ub);
    s.soft[0] = in.flag();
    if (s.soft[0]) {
      s.Z_lb(0) = in.real(1.0, 10.0);
      s.Z_ub(0) = in.real(1.0, 10.0);
      s.z_lb(0) = in.real(10.0, 10.0);
      s.z_ub(0) = in.real(10.0, 10.0);
    }
  }
}

// A kOk point meets its bounds to tol_ineq (solver.hpp); any other status returns inputs
// projected onto them, exactly.
void check(const Qp& qp, const Solution& sol, gust::Status s, double tol_ineq) {
  const double tol = s == gust::Status::kOk ? tol_ineq : 0.0;
  GUST_FUZZ_CHECK(gust_fuzz::valid_status(s));
  GUST_FUZZ_CHECK(gust_fuzz::valid_status(sol.stats.status));
  if (!sol.all_finite()) {
    std::fprintf(stderr, "N=%d status=%s (algorithm %d) fallback %d, u:", qp.horizon(), gust::to_string(s),
                 int(sol.stats.algorithm), int(sol.stats.fallback));
    for (int k = 0; k < qp.horizon(); ++k)
      std::fprintf(stderr, " [%g %g] in [%g %g]x[%g %g]", sol.u[k](0), sol.u[k](1), qp[k].u_lb(0), qp[k].u_ub(0),
                   qp[k].u_lb(1), qp[k].u_ub(1));
    std::fprintf(stderr, "\n");
  }
  GUST_FUZZ_CHECK(sol.all_finite());
  for (int k = 0; k < qp.horizon(); ++k) {
    const auto& st = qp[k];
    for (int i = 0; i < NU; ++i) {
      const double lb = st.u_lb(i), ub = st.u_ub(i);
      constexpr double inf = std::numeric_limits<double>::infinity();
      if (!(lb <= ub) || lb == inf || ub == -inf) continue;  // NaN, crossed, or no finite value inside
      const double u = sol.u[static_cast<std::size_t>(k)](i);
      const double sl = std::isfinite(lb) ? tol * (1.0 + std::abs(lb)) : 0.0;
      const double su = std::isfinite(ub) ? tol * (1.0 + std::abs(ub)) : 0.0;
      if (!(u >= lb - sl && u <= ub + su))
        std::fprintf(stderr, "N=%d status=%s (stats %s, fallback %d) u[%d](%d)=%.17g bounds [%.17g, %.17g]\n",
                     qp.horizon(), gust::to_string(s), gust::to_string(sol.stats.status),
                     int(sol.stats.fallback), k, i, u, lb, ub);
      GUST_FUZZ_CHECK(u >= lb - sl);
      GUST_FUZZ_CHECK(u <= ub + su);
    }
  }
}

#ifdef GUST_FUZZ_DUMP
template <class M>
void dump_m(const char* name, int k, const M& m) {
  std::printf("qp[%d].%s <<", k, name);
  for (int i = 0; i < m.rows(); ++i)
    for (int j = 0; j < m.cols(); ++j) std::printf("%s %.17g", i + j == 0 ? "" : ",", m(i, j));
  std::printf(";\n");
}
void dump(const Qp& qp, const gust::Vec<double, NX>& x0, unsigned ob) {
  std::printf("// N = %d, options byte 0x%02x\n", qp.horizon(), ob);
  for (int k = 0; k <= qp.horizon(); ++k) {
    const auto& s = qp[k];
    dump_m("Q", k, s.Q), dump_m("S", k, s.S), dump_m("R", k, s.R), dump_m("q", k, s.q), dump_m("r", k, s.r);
    dump_m("A", k, s.A), dump_m("B", k, s.B), dump_m("b", k, s.b);
    dump_m("x_lb", k, s.x_lb), dump_m("x_ub", k, s.x_ub), dump_m("u_lb", k, s.u_lb), dump_m("u_ub", k, s.u_ub);
    dump_m("C", k, s.C), dump_m("D", k, s.D), dump_m("g_lb", k, s.g_lb), dump_m("g_ub", k, s.g_ub);
    std::printf("qp[%d].soft[0] = %d;\n", k, int(s.soft[0]));
    dump_m("Z_lb", k, s.Z_lb), dump_m("Z_ub", k, s.Z_ub), dump_m("z_lb", k, s.z_lb), dump_m("z_ub", k, s.z_ub);
  }
  dump_m("x0", -1, x0);
}
#endif

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  gust_fuzz::Input in(data, size);
  const int N = in.range(1, 8);
  gust::mpc::QpOptions<double> o;
  const std::uint8_t ob = in.byte();
  o.algorithm = ob & 1u ? gust::mpc::QpAlgorithm::kInteriorPoint : gust::mpc::QpAlgorithm::kActiveSet;
  o.warm_start = (ob & 2u) != 0;
  o.fallback_to_ipm = (ob & 4u) == 0;
  o.polish = (ob & 8u) == 0;
  o.compute_residuals = (ob & 16u) == 0;
  if (ob & 32u) {
    o.max_iter_active_set = in.range(1, 10);
    o.max_iter_ipm = in.range(1, 10);
    o.max_iter_alm = in.range(1, 10);
  }
  if (ob & 64u) o.max_refinement = in.range(-1, 3);
  Solver solver(gust::mpc::QpDims<NX, NU, NG>{N}, o);
  if (!solver.configured()) return 0;  // options out of their documented ranges
  Qp qp(N);
  Solution sol(N);
  fill_problem(in, qp);
  gust::Vec<double, NX> x0;
  for (int i = 0; i < NX; ++i) x0(i) = in.real(0.0, 2.0);
#ifdef GUST_FUZZ_DUMP  // -DGUST_FUZZ_DUMP: print the decoded problem (to write a regression test)
  dump(qp, x0, ob);
#endif
  solver.prepare(qp);
  gust::Status s = solver.solve(x0, sol);
  check(qp, sol, s, o.tol_ineq);
  // A shifted warm start on the same data.
  solver.shift_warm_start();
  solver.prepare(qp);
  s = solver.solve(x0, sol);
  check(qp, sol, s, o.tol_ineq);
  // New data (possibly), warm-started from the last solution.
  if (!in.empty()) {
    if (in.flag()) fill_problem(in, qp);
    for (int i = 0; i < NX; ++i) x0(i) = in.real(x0(i), 0.5);
    solver.set_warm_start(sol);
    solver.prepare(qp);
    s = solver.solve(x0, sol);
    check(qp, sol, s, o.tol_ineq);
  }
  return 0;
}
