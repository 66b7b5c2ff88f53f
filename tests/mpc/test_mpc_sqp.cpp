// The SQP against Ipopt on the identical NLP: ≥ 20 seeded instances per variant (plain and
// soft-constrained), several with active input bounds and active cross-track slacks; full SQP
// must reach Ipopt's solution (max |u − u_Ipopt| ≤ 1e-5, objective within 1e-6 relative) with
// an NLP KKT residual ≤ 1e-8; real-time iterations repeated on a fixed problem must converge to
// the same point. The SQP's robustness: fallbacks (NaN input, failed QP, exhausted plan, full
// SQP at its iteration limit) and invalid configurations.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdio>
#include <limits>
#include <string>

#include "gust/mpc/sqp.hpp"
#include "mpc_test_support.hpp"
#if defined(GUST_WITH_IPOPT)
#include "gust/mpc/ipopt_reference.hpp"
#endif

namespace {

using gust::Status;
using gust::mpc::FallbackKind;
using gust::mpc::MpcConfig;
using gust::mpc::OcpData;
using gust::mpc::SqpMode;
using gust::mpc::SqpOptions;
using gust::mpc::SqpSolver;

constexpr double kNaNValue = std::numeric_limits<double>::quiet_NaN();

// The comparison with Ipopt is about the solver, not the tuning: it keeps the OCP it was
// written for (issue 6's mav_control_rw weights, 25° and [5, 20] m/s² bounds, the AscTec
// attitude model). On the preset of issue 12 Ipopt itself stops short of kOk on instance 1
// ("saturating", plain), where the SQP converges.
MpcConfig<double> config_for(int NG) {
  auto cfg = MpcConfig<double>::hummingbird();
  cfg.q_pos << 80, 80, 120;
  cfg.q_vel << 80, 80, 100;
  cfg.r_u << 1, 50, 50;
  cfg.thrust_min = 5;
  cfg.thrust_max = 20;
  cfg.roll_max = cfg.pitch_max = 0.43633231299858238;
  cfg.model.tau_roll = 0.20;
  cfg.model.k_roll = 0.85;
  cfg.model.tau_pitch = 0.23;
  cfg.model.k_pitch = 0.86;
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

TEST_CASE("mpc sqp: fallbacks to the shifted previous solution, then to hover", "[mpc][sqp][fallback]") {
  auto cfg = gust::mpc::MpcConfig<double>::hummingbird();
  gust::mpc::SqpSolver<double, 0> sqp(cfg);
  gust::mpc::OcpData<double, 0> data(cfg.N);
  gust_test::Rng rng(622);
  const auto in = gust_test::random_instance(rng, 1);
  gust_test::fill_data(in, cfg, data);
  // No previous solution: hover.
  data.a_ext.x() = kNaNValue;
  CHECK(sqp.step(data, in.x0) == Status::kNanInput);
  CHECK(sqp.stats().fallback == FallbackKind::kHover);
  CHECK(sqp.first_input().isApprox(gust::Vec<double, 3>(9.81, 0, 0)));
  // A good call, then NaN: the plan advanced by its age.
  gust_test::fill_data(in, cfg, data);
  REQUIRE(sqp.step(data, in.x0) == Status::kOk);
  const auto plan = sqp.solution().u;
  for (int age = 1; age <= 3; ++age) {
    sqp.shift(1.0, data.a_ext);
    CHECK(sqp.step(data, gust::Vec<double, 9>::Constant(kNaNValue)) == Status::kNanInput);
    CHECK(sqp.stats().fallback == FallbackKind::kShiftedPrevious);
    CHECK(sqp.first_input() == plan[static_cast<size_t>(age)]);
  }
  // A failing QP (iteration limit 1, no IPM fallback) from a cold start far away.
  auto opt = sqp.options();
  opt.qp.max_iter_active_set = 1;
  opt.qp.fallback_to_ipm = false;
  REQUIRE(sqp.set_options(opt) == Status::kOk);
  sqp.reset();
  gust::Vec<double, 9> far = in.x0;
  far.segment<3>(0) += Eigen::Vector3d(8, -8, 5);
  CHECK(sqp.step(data, far) == Status::kQpFailure);
  CHECK(sqp.stats().qp_status == Status::kMaxIter);
  CHECK(sqp.stats().fallback == FallbackKind::kHover);
  CHECK(sqp.first_input().allFinite());
  // The plan runs out after N intervals.
  opt = gust::mpc::SqpOptions<double>{};
  REQUIRE(sqp.set_options(opt) == Status::kOk);
  sqp.reset();
  REQUIRE(sqp.step(data, in.x0) == Status::kOk);
  for (int age = 1; age <= cfg.N; ++age) {
    sqp.shift(1.0, data.a_ext);
    sqp.step(data, gust::Vec<double, 9>::Constant(kNaNValue));
  }
  CHECK(sqp.stats().fallback == FallbackKind::kHover);
  // ... and a good call recovers.
  CHECK(sqp.step(data, in.x0) == Status::kOk);
  CHECK(sqp.stats().fallback == FallbackKind::kNone);
}

TEST_CASE("mpc sqp: full SQP that hits its iteration limit reports it and falls back",
          "[mpc][sqp][fallback]") {
  auto cfg = gust::mpc::MpcConfig<double>::hummingbird();
  gust::mpc::SqpOptions<double> opt;
  opt.mode = SqpMode::kFull;
  opt.max_iter = 1;
  gust::mpc::SqpSolver<double, 0> sqp(cfg, opt);
  gust::mpc::OcpData<double, 0> data(cfg.N);
  gust_test::Rng rng(623);
  const auto in = gust_test::random_instance(rng, 1);
  gust_test::fill_data(in, cfg, data);
  CHECK(sqp.step(data, in.x0) == Status::kMaxIter);
  CHECK(sqp.stats().fallback == FallbackKind::kHover);
  opt.accept_unconverged = true;
  REQUIRE(sqp.set_options(opt) == Status::kOk);
  sqp.reset();
  CHECK(sqp.step(data, in.x0) == Status::kMaxIter);
  CHECK(sqp.stats().fallback == FallbackKind::kNone);
  CHECK(sqp.stats().iterations == 1);
}

namespace {

// An SqpSolver built from an invalid configuration: not configured, says why (the same message
// as the static check), runs nothing and outputs level hover.
template <typename Solver>
void check_invalid_solver(const Solver& built, const gust::Validation& expected, const char* field) {
  Solver sqp = built;
  INFO("expected a message naming " << field << ", got: " << sqp.validation().c_str());
  CHECK_FALSE(sqp.configured());
  CHECK_FALSE(expected.ok());
  CHECK(sqp.validation().message() == expected.message());
  CHECK_THAT(std::string(sqp.validation().message()), Catch::Contains(field));
  typename Solver::Data data(20);
  const gust::Vec<double, 9> x0 = gust::Vec<double, 9>::Zero();
  CHECK(sqp.step(data, x0) == Status::kInvalidConfig);
  CHECK(sqp.prepare(data) == Status::kInvalidConfig);
  CHECK(sqp.feedback(x0) == Status::kInvalidConfig);
  CHECK(sqp.solve(data, x0) == Status::kInvalidConfig);
  CHECK(sqp.stats().status == Status::kInvalidConfig);
  CHECK(sqp.first_input().allFinite());
  CHECK(sqp.first_input()(1) == 0.0);
  CHECK(sqp.first_input()(2) == 0.0);
  CHECK(sqp.set_options(gust::mpc::SqpOptions<double>{}) == Status::kInvalidConfig);
}

}  // namespace

TEST_CASE("mpc config: validation names the bad field", "[mpc][config]") {
  using Solver = gust::mpc::SqpSolver<double>;
  using SoftSolver = gust::mpc::SqpSolver<double, 2>;
  auto cfg = gust::mpc::MpcConfig<double>::hummingbird();
  CHECK(cfg.validate().ok());
  CHECK(Solver(cfg).configured());
  CHECK(Solver(cfg).validation().ok());
  cfg.thrust_max = 4.0;
  check_invalid_solver(Solver(cfg), Solver::validate(cfg), "thrust_min");
  cfg = gust::mpc::MpcConfig<double>::hummingbird();
  cfg.model.tau_roll = -1;
  check_invalid_solver(Solver(cfg), Solver::validate(cfg), "tau_roll");
  cfg = gust::mpc::MpcConfig<double>::hummingbird();
  cfg.N = 0;  // never sizes a buffer from it
  check_invalid_solver(Solver(cfg), Solver::validate(cfg), "mpc.N");
  CHECK(Solver(cfg).horizon() == 1);
  gust::mpc::SqpOptions<double> opt;
  opt.backtrack = 2.0;
  check_invalid_solver(Solver(gust::mpc::MpcConfig<double>{}, opt),
                       Solver::validate(gust::mpc::MpcConfig<double>{}, opt), "backtrack");
  // Soft rows without soft.enabled, and soft.enabled without soft rows.
  check_invalid_solver(SoftSolver(gust::mpc::MpcConfig<double>{}),
                       SoftSolver::validate(gust::mpc::MpcConfig<double>{}), "mpc.soft.enabled");
  cfg = gust::mpc::MpcConfig<double>::hummingbird();
  cfg.soft.enabled = true;
  CHECK(SoftSolver(cfg).configured());
  check_invalid_solver(Solver(cfg), Solver::validate(cfg), "mpc.soft.enabled");
  // Data from an invalid horizon: sized for N = 1, rejected by the solver.
  const gust::mpc::OcpData<double, 0> bad_data(0);
  CHECK_FALSE(bad_data.configured());
  CHECK_THAT(std::string(bad_data.validation().message()), Catch::Contains("ocp_dims.N"));
  CHECK(bad_data.horizon() == 1);
  {
    cfg = gust::mpc::MpcConfig<double>::hummingbird();
    cfg.N = 1;
    Solver one(cfg);
    REQUIRE(one.configured());
    CHECK(one.prepare(bad_data) == Status::kInvalidConfig);
    CHECK(one.feedback(gust::Vec<double, 9>::Zero()) == Status::kInvalidConfig);
    CHECK(one.first_input().allFinite());
  }
  // A terminal-weight DARE that does not converge.
  cfg = gust::mpc::MpcConfig<double>::hummingbird();
  cfg.dare_max_iter = 1;
  check_invalid_solver(Solver(cfg), Solver::validate(cfg), "dare_max_iter");
}

TEST_CASE("sqp: built without the QP's interior point, options that need it are refused", "[mpc]") {
  gust::mpc::MpcConfig<double> cfg = gust::mpc::MpcConfig<double>::hummingbird();
  gust::mpc::SqpOptions<double> lean;
  lean.qp.fallback_to_ipm = false;
  gust::mpc::SqpSolver<double> sqp(cfg, lean);
  REQUIRE(sqp.configured());
  gust::mpc::SqpOptions<double> with_ipm = lean;
  with_ipm.qp.fallback_to_ipm = true;
  with_ipm.max_iter = 7;
  CHECK(sqp.set_options(with_ipm) == Status::kInvalidArgument);
  CHECK(sqp.options().max_iter == lean.max_iter);  // nothing changed
  CHECK_FALSE(sqp.options().qp.fallback_to_ipm);
  gust::mpc::SqpOptions<double> retune = lean;
  retune.max_iter = 7;
  CHECK(sqp.set_options(retune) == Status::kOk);
  CHECK(sqp.options().max_iter == 7);
}
