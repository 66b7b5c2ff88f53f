// The SQP against Ipopt on the identical NLP: ≥ 20 seeded instances per variant (plain and
// soft-constrained), several with active input bounds and active cross-track slacks; full SQP
// must reach Ipopt's solution (max |u − u_Ipopt| ≤ 1e-5, objective within 1e-6 relative) with
// an NLP KKT residual ≤ 1e-8; real-time iterations repeated on a fixed problem must converge to
// the same point.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdio>

#include "gust/mpc/sqp.hpp"
#include "mpc_test_support.hpp"
#if defined(GUST_WITH_IPOPT)
#include "gust/mpc/ipopt_reference.hpp"
#endif

namespace {

using gust::mpc::MpcConfig;
using gust::mpc::OcpData;
using gust::mpc::SqpMode;
using gust::mpc::SqpOptions;
using gust::mpc::SqpSolver;

MpcConfig<double> config_for(int NG) {
  auto cfg = MpcConfig<double>::hummingbird();
  cfg.soft.enabled = NG > 0;
  return cfg;
}

SqpOptions<double> full_options() {
  SqpOptions<double> opt;
  opt.mode = SqpMode::kFull;
  opt.max_iter = 200;
  return opt;
}

template <int NG>
double max_input_difference(const gust::mpc::OcpSolution<double, NG>& a,
                            const gust::mpc::OcpSolution<double, NG>& b) {
  double d = 0.0;
  for (size_t k = 0; k < a.u.size(); ++k) d = std::max(d, (a.u[k] - b.u[k]).cwiseAbs().maxCoeff());
  return d;
}

template <int NG>
void check_against_ipopt(unsigned seed) {
#if defined(GUST_WITH_IPOPT)
  const auto cfg = config_for(NG);
  SqpSolver<double, NG> sqp(cfg, full_options());
  gust::mpc::IpoptReference<NG> ipopt(cfg);
  REQUIRE((ipopt.terminal_weight() - sqp.terminal_weight()).cwiseAbs().maxCoeff() == 0.0);
  OcpData<double, NG> data(cfg.N);
  gust_test::Rng rng(seed);
  int active_bounds = 0, active_slacks = 0;
  double worst_du = 0.0, worst_obj = 0.0, worst_kkt = 0.0;
  const int kInstances = 24;
  for (int i = 0; i < kInstances; ++i) {
    // With the slack rows active the dynamics multipliers are large (|π| ~ 1e5 at 2.5 m/s
    // velocity errors) and the Gauss-Newton contraction exceeds one; see docs/mpc.md.
    const gust_test::Instance in = gust_test::random_instance(rng, i, NG > 0 ? 0.6 : 1.0);
    gust_test::fill_data(in, cfg, data);
    sqp.reset();
    const gust::Status st = sqp.solve(data, in.x0);
    const auto& s = sqp.stats();
    const auto ref = ipopt.solve(data, in.x0);
    REQUIRE(ref.status == gust::Status::kOk);
    const double du = max_input_difference(sqp.solution(), ref.solution);
    const double J = sqp.objective(data);
    const double rel_obj = std::abs(J - ref.objective) / std::max(1.0, std::abs(ref.objective));
    bool bound = false, slack = false;
    for (const auto& u : sqp.solution().u)
      bound = bound || ((u - cfg.u_lb()).cwiseAbs().minCoeff() < 1e-9) ||
              ((u - cfg.u_ub()).cwiseAbs().minCoeff() < 1e-9);
    // maxCoeff() of the empty slack vectors (NG = 0) is an Eigen assertion.
    if constexpr (NG > 0)
      for (size_t k = 0; k < sqp.solution().s_ub.size(); ++k)
        slack = slack || std::max(sqp.solution().s_lb[k].maxCoeff(), sqp.solution().s_ub[k].maxCoeff()) > 1e-6;
    active_bounds += bound;
    active_slacks += slack;
    std::printf("NG=%d #%2d %-26s sqp it %2d  kkt %.2e  max|du| %.2e  rel obj %.2e  J %.6g  ipopt it %3d%s%s\n",
                NG, i, in.kind, s.iterations, s.kkt(), du, rel_obj, J, ref.iterations,
                bound ? "  [bounds]" : "", slack ? "  [slack]" : "");
    INFO("instance " << i << " (" << in.kind << "), status " << gust::to_string(st));
    CHECK(st == gust::Status::kOk);
    CHECK(s.converged);
    CHECK(s.kkt() <= 1e-8);
    CHECK(du <= 1e-5);
    CHECK(rel_obj <= 1e-6);
    worst_du = std::max(worst_du, du);
    worst_obj = std::max(worst_obj, rel_obj);
    worst_kkt = std::max(worst_kkt, s.kkt());
  }
  std::printf("NG=%d: %d instances, %d with active input bounds, %d with active slacks; worst max|du| %.2e, rel obj %.2e, kkt %.2e\n",
              NG, kInstances, active_bounds, active_slacks, worst_du, worst_obj, worst_kkt);
  CHECK(active_bounds >= 4);
  if (NG > 0) CHECK(active_slacks >= 4);
#else
  (void)seed;
  WARN("built without GUST_WITH_IPOPT: the Ipopt comparison is skipped");
#endif
}

}  // namespace

TEST_CASE("mpc sqp: full SQP reaches Ipopt's solution, plain", "[mpc][sqp][ipopt]") {
  check_against_ipopt<0>(611);
}

TEST_CASE("mpc sqp: full SQP reaches Ipopt's solution, soft cross-track constraint",
          "[mpc][sqp][ipopt]") {
  check_against_ipopt<2>(612);
}

#if defined(GUST_WITH_IPOPT)
TEST_CASE("mpc ipopt reference: Gauss-Newton and L-BFGS Hessians reach the same point",
          "[mpc][ipopt]") {
  const auto cfg = config_for(2);
  gust::mpc::IpoptReferenceOptions lbfgs;
  lbfgs.hessian = gust::mpc::IpoptHessian::kLimitedMemory;
  gust::mpc::IpoptReference<2> gn(cfg), lm(cfg, lbfgs);
  OcpData<double, 2> data(cfg.N);
  gust_test::Rng rng(613);
  int both = 0;
  for (int i = 0; i < 5; ++i) {
    const auto in = gust_test::random_instance(rng, i);
    gust_test::fill_data(in, cfg, data);
    const auto a = gn.solve(data, in.x0);
    const auto b = lm.solve(data, in.x0);
    REQUIRE(a.status == gust::Status::kOk);
    std::printf("ipopt GN %3d it, L-BFGS %3d it (status %d): max|du| %.2e\n", a.iterations,
                b.iterations, b.ipopt_status, max_input_difference(a.solution, b.solution));
    if (b.status != gust::Status::kOk) continue;  // L-BFGS stalls on some instances (counted)
    ++both;
    CHECK(max_input_difference(a.solution, b.solution) <= 1e-6);
    CHECK(std::abs(a.objective - b.objective) <= 1e-8 * std::max(1.0, std::abs(a.objective)));
  }
  CHECK(both >= 3);
}
#endif

TEST_CASE("mpc sqp: repeated real-time iterations converge to the full SQP solution",
          "[mpc][sqp][rti]") {
  for (int NG : {0, 2}) {
    gust_test::Rng rng(614 + NG);
    auto run = [&](auto tag) {
      constexpr int G = decltype(tag)::value;
      const auto cfg = config_for(G);
      SqpSolver<double, G> full(cfg, full_options());
      SqpOptions<double> rti_opt;  // default: real-time iteration
      // Accurate QPs, so that the RTI fixed point is resolved to the NLP tolerance.
      rti_opt.qp.tol_stat = rti_opt.qp.tol_eq = rti_opt.qp.tol_ineq = rti_opt.qp.tol_comp = 1e-10;
      SqpSolver<double, G> rti(cfg, rti_opt);
      OcpData<double, G> data(cfg.N);
      for (int i = 0; i < 8; ++i) {
        const auto in = gust_test::random_instance(rng, i);
        gust_test::fill_data(in, cfg, data);
        full.reset();
        REQUIRE(full.solve(data, in.x0) == gust::Status::kOk);
        rti.reset();
        rti.initialize(data, in.x0);
        int it = 0;
        for (; it < 100; ++it) {
          REQUIRE(rti.prepare(data) == gust::Status::kOk);  // KKT residual of the iterate
          if (rti.stats().kkt() <= 1e-8) break;
          REQUIRE(rti.feedback(in.x0) == gust::Status::kOk);
        }
        const double du = max_input_difference(rti.solution(), full.solution());
        std::printf("NG=%d #%d %-26s RTI iterations to KKT 1e-8: %2d, max|u - u_full| %.2e\n", G, i,
                    in.kind, it, du);
        CHECK(rti.stats().kkt() <= 1e-8);
        CHECK(du <= 1e-7);
      }
    };
    if (NG == 0) run(std::integral_constant<int, 0>{});
    else run(std::integral_constant<int, 2>{});
  }
}

TEST_CASE("mpc sqp: one RTI from the converged solution stays there", "[mpc][sqp][rti]") {
  const auto cfg = config_for(0);
  SqpSolver<double, 0> sqp(cfg, full_options());
  OcpData<double, 0> data(cfg.N);
  gust_test::Rng rng(615);
  const auto in = gust_test::random_instance(rng, 1);
  gust_test::fill_data(in, cfg, data);
  REQUIRE(sqp.solve(data, in.x0) == gust::Status::kOk);
  const auto u_full = sqp.solution().u;
  auto opt = full_options();
  opt.mode = SqpMode::kRealTimeIteration;
  opt.qp.tol_stat = opt.qp.tol_eq = opt.qp.tol_ineq = opt.qp.tol_comp = 1e-10;
  REQUIRE(sqp.set_options(opt) == gust::Status::kOk);
  REQUIRE(sqp.prepare(data) == gust::Status::kOk);
  CHECK(sqp.stats().kkt() <= 1e-8);
  REQUIRE(sqp.feedback(in.x0) == gust::Status::kOk);
  double du = 0;
  for (size_t k = 0; k < u_full.size(); ++k) du = std::max(du, (sqp.solution().u[k] - u_full[k]).cwiseAbs().maxCoeff());
  CHECK(du <= 1e-9);
}
