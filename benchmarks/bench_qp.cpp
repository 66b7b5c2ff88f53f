// gust_bench_qp: the structured QP solver on MPC-like QPs (the quadrotor linearized at
// hover, Ts = 0.1 s, reference weights and input limits, optional soft corridor on cross-track
// and altitude errors), in a deterministic closed loop: at every call the QP of the current
// horizon is prepared before the state is "measured" (real-time iteration), then solved from
// the plant state, and the working set is shifted for the next call.
//
//   gust_bench_qp                      timing table: N = 10, 20, 40, 80; active set (prepare
//                                      and solve timed separately) and interior point
//   gust_bench_qp --callgrind CALLS [--N n] [--soft] [--ipm]
//                                      a fixed sequence for valgrind --tool=callgrind
//                                      --toggle-collect='*qp_prepare*'
//                                      --toggle-collect='*qp_feedback*'; the inclusive costs
//                                      (callgrind_annotate --inclusive=yes) divided by CALLS
//                                      are the per-phase instruction counts.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "gust/mpc/qp/qp.hpp"
#include "mpc/hover_qp_model.hpp"

namespace {

using Clock = std::chrono::steady_clock;

template <int NG>
using Solver = gust::mpc::OcpQpSolver<double, 9, 3, NG>;
template <int NG>
using Problem = gust::mpc::OcpQp<double, 9, 3, NG>;
template <int NG>
using Solution = gust::mpc::OcpQpSolution<double, 9, 3, NG>;

// Out-of-line phases, so that callgrind attributes instructions to them.
template <int NG>
__attribute__((noinline)) void qp_fill(const qp_test::HoverQp<NG>& model, Problem<NG>& qp, double t) {
  model.fill(qp, t);
}
template <int NG>
__attribute__((noinline)) gust::Status qp_prepare(Solver<NG>& s, const Problem<NG>& qp) {
  return s.prepare(qp);
}
template <int NG>
__attribute__((noinline)) gust::Status qp_feedback(Solver<NG>& s, const qp_test::Vec9& x0,
                                                   Solution<NG>& sol) {
  return s.solve(x0, sol);
}
template <int NG>
__attribute__((noinline)) void qp_shift(Solver<NG>& s) {
  s.shift_warm_start();
}

struct Series {
  std::vector<double> prep_us, solve_us;
  double iters = 0, alm = 0, factorized = 0, max_res = 0;
  int fallbacks = 0, failures = 0, calls = 0;
};

double pct(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size() - 1) + 0.5));
  return v[i];
}

template <int NG>
Series run(int N, gust::mpc::QpAlgorithm alg, int calls, bool timing, bool compute_residuals) {
  qp_test::HoverQp<NG> model;
  Problem<NG> qp(N);
  Solution<NG> sol(N);
  gust::mpc::QpOptions<double> opt;
  opt.algorithm = alg;
  opt.compute_residuals = compute_residuals;
  Solver<NG> solver({N}, opt);
  qp_test::Vec9 x = qp_test::Scenario::reference(0.0);
  x(1) = 0.6;   // start outside the lateral corridor
  x(2) = -0.5;
  Series s;
  for (int c = 0; c < calls; ++c) {
    const double t = c * model.cfg.Ts;
    qp_fill(model, qp, t);
    const auto t0 = Clock::now();
    qp_prepare(solver, qp);
    const auto t1 = Clock::now();
    const gust::Status st = qp_feedback(solver, x, sol);
    const auto t2 = Clock::now();
    qp_shift(solver);
    if (timing) {
      s.prep_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      s.solve_us.push_back(std::chrono::duration<double, std::micro>(t2 - t1).count());
    }
    s.calls++;
    s.iters += sol.stats.iterations;
    s.alm += sol.stats.alm_iterations;
    s.factorized += sol.stats.stages_factorized;
    s.fallbacks += sol.stats.fallback;
    s.failures += st != gust::Status::kOk;
    if (compute_residuals)
      s.max_res = std::max({s.max_res, sol.stats.res_stat, sol.stats.res_eq, sol.stats.res_ineq,
                            sol.stats.res_comp});
    x = model.step(x, sol.u[0], t);
  }
  return s;
}

template <int NG>
void table_rows(gust::mpc::QpAlgorithm alg, int calls) {
  for (int N : {10, 20, 40, 80}) {
    run<NG>(N, alg, 50, false, false);  // warm caches
    const Series s = run<NG>(N, alg, calls, true, false);
    const Series r = run<NG>(N, alg, calls, false, true);  // residuals, untimed
    std::vector<double> total(s.prep_us.size());
    for (size_t i = 0; i < total.size(); ++i) total[i] = s.prep_us[i] + s.solve_us[i];
    auto row = [&](const char* what, const std::vector<double>& v) {
      std::printf("  %-22s N=%-3d  min %8.1f  med %8.1f  p99 %8.1f  max %8.1f us\n", what, N,
                  pct(v, 0.0), pct(v, 0.5), pct(v, 0.99), pct(v, 1.0));
    };
    if (alg == gust::mpc::QpAlgorithm::kActiveSet) {
      row("prepare", s.prep_us);
      row("solve (feedback)", s.solve_us);
    }
    row("total", total);
    std::printf("  %-22s N=%-3d  iterations/call %.2f  multiplier updates/call %.2f  "
                "stages refactorized in solve/call %.1f  fallbacks %d  failures %d  max KKT res %.1e\n",
                "", N, s.iters / s.calls, s.alm / s.calls, s.factorized / s.calls, s.fallbacks,
                s.failures, r.max_res);
  }
}

}  // namespace

int main(int argc, char** argv) {
  int callgrind_calls = 0;
  int N = 20;
  bool soft = false;
  bool ipm = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--callgrind") && i + 1 < argc) callgrind_calls = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--N") && i + 1 < argc) N = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--soft")) soft = true;
    else if (!std::strcmp(argv[i], "--ipm")) ipm = true;
    else {
      std::fprintf(stderr, "usage: %s [--callgrind CALLS [--N n] [--soft] [--ipm]]\n", argv[0]);
      return 2;
    }
  }
  const auto alg = ipm ? gust::mpc::QpAlgorithm::kInteriorPoint : gust::mpc::QpAlgorithm::kActiveSet;
  if (callgrind_calls > 0) {
    const Series s = soft ? run<2>(N, alg, callgrind_calls, false, false)
                          : run<0>(N, alg, callgrind_calls, false, false);
    std::printf("%s, %s, N=%d: %d calls, iterations/call %.2f, multiplier updates/call %.2f, "
                "fallbacks %d, failures %d\n",
                ipm ? "interior point" : "active set", soft ? "soft corridor" : "input bounds only",
                N, s.calls, s.iters / s.calls, s.alm / s.calls, s.fallbacks, s.failures);
    return 0;
  }
  const int calls = 600;
  std::printf("gust structured QP, hover quadrotor (NX=9, NU=3), %d closed-loop calls\n", calls);
  std::printf("active set (RTI: prepare before the state arrives, solve = feedback), input bounds:\n");
  table_rows<0>(gust::mpc::QpAlgorithm::kActiveSet, calls);
  std::printf("active set, input bounds + soft corridor (NG=2):\n");
  table_rows<2>(gust::mpc::QpAlgorithm::kActiveSet, calls);
  std::printf("interior point (+ polish), input bounds:\n");
  table_rows<0>(gust::mpc::QpAlgorithm::kInteriorPoint, calls);
  std::printf("interior point (+ polish), input bounds + soft corridor (NG=2):\n");
  table_rows<2>(gust::mpc::QpAlgorithm::kInteriorPoint, calls);
  return 0;
}
