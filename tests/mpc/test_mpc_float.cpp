// Float instantiation (microcontrollers): every member of the MPC's public types compiles for
// float, explicitly instantiated in this one file, and the float controller and QP solver run.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "../../benchmarks/common/synthetic_landing.hpp"
#include "gust/mpc/mpc.hpp"
#include "hover_qp_model.hpp"
#include "mpc_test_support.hpp"

// Every member must compile for float (microcontrollers).
template class gust::mpc::SqpSolver<float, 0>;
template class gust::mpc::SqpSolver<float, 2>;
template class gust::mpc::MpcController<float>;
template class gust::mpc::MpcController<float, 2>;
template struct gust::mpc::OcpData<float, 2>;
template class gust::mpc::OcpQp<float, 9, 3, 2>;
template class gust::mpc::OcpQpSolver<float, 9, 3, 2>;
template class gust::mpc::OcpQpSolver<float, 9, 3, 0>;
template struct gust::mpc::OcpQpSolution<float, 9, 3, 2>;
template class gust::mpc::KktEvaluator<float, 9, 3, 2>;
template class gust::mpc::ShootingModel<float>;
template struct gust::mpc::MpcConfig<float>;
template gust::mpc::StageReference<float> gust::mpc::steady_state_reference<float>(
    const gust::PositionReference<float>&, const gust::Vec3<float>&, float,
    const gust::mpc::MpcConfig<float>&) noexcept;
template gust::mpc::DareResult<float> gust::mpc::terminal_weight_dare<float>(
    const gust::mpc::ShootingModel<float>&, const gust::Vec<float, 9>&, const gust::Vec<float, 3>&,
    int, float);

using gust::Status;

TEST_CASE("mpc: float controller runs and holds hover", "[mpc][float]") {
  gust::mpc::MpcController<float> mpc;
  gust_test::LineReference<float> ref;
  gust::ControllerInput<float> in;
  in.reference = &ref;
  in.dt = 0.01f;
  gust::AttitudeThrustSetpoint<float> sp;
  const Status st = mpc.compute(in, &sp);
  CHECK(gust::is_ok(st));
  CHECK(sp.thrust == Approx(0.7f * 9.81f).epsilon(1e-3));
}

namespace {

gust::mpc::OcpQp<float, 9, 3, 2> float_hover_qp(int N) {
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
  return qp;
}

}  // namespace

TEST_CASE("QP: float instantiation solves a hover QP", "[qp]") {
  using SolverF = gust::mpc::OcpQpSolver<float, 9, 3, 2>;
  const int N = 10;
  const auto qp = float_hover_qp(N);
  Eigen::Matrix<float, 9, 1> x0 = Eigen::Matrix<float, 9, 1>::Zero();
  x0(1) = 0.5f;
  // The default float tolerances (the DARE terminal weight is ~1e3, so stationarity meets
  // them only through its rounding floor), both algorithms, with the independent KKT check.
  for (const auto alg : {gust::mpc::QpAlgorithm::kActiveSet, gust::mpc::QpAlgorithm::kInteriorPoint}) {
    gust::mpc::QpOptions<float> o;
    o.algorithm = alg;
    SolverF solver(gust::mpc::QpDims<9, 3, 2>{N}, o);
    gust::mpc::OcpQpSolution<float, 9, 3, 2> sol(N);
    const Status st = solver.solve(qp, x0, sol);
    INFO(gust::mpc::to_string(alg) << ": status " << gust::to_string(st) << " stat " << sol.stats.res_stat
                                   << " above floor " << sol.stats.res_stat_excess << " comp "
                                   << sol.stats.res_comp << " eq " << sol.stats.res_eq << " ineq " << sol.stats.res_ineq
                                   << " dual " << sol.stats.res_dual << " fallback " << sol.stats.fallback);
    CHECK(gust::is_ok(st));
    CHECK_FALSE(sol.stats.fallback);
    CHECK(sol.all_finite());
    CHECK(sol.stats.res_stat_excess <= o.tol_stat);
    CHECK(sol.stats.res_stat_excess <= sol.stats.res_stat);
  }
}

// The soft-constrained RTI in float where the slack does work: gust_bench_mpc's synthetic
// landing, flown by the double controller, replayed through SqpSolver<float, 2> and
// <double, 2> with default options. Before the stationarity test knew its rounding floor, the
// float QP failed in 185 of these 400 calls once the slack became active (its stationarity
// stalled at ~1e-4 against multipliers of ~1e3) and its inputs wandered off the double ones.
TEST_CASE("mpc: float soft RTI converges where the slack is active", "[mpc][float]") {
  struct Sample {
    double t;
    gust::Vec<double, 9> x;
    gust::Vec3<double> f;
  };
  gust::mpc::MpcControllerConfig<double> ccfg;
  gust::mpc::MpcController<double> ctrl(ccfg);
  gust_bench::SyntheticLanding<double> loop(ccfg);
  std::vector<Sample> rec;
  for (int i = 0; i < 400; ++i)
    loop.step(
        ctrl, i, [&](double t, const gust::Vec<double, 9>& x, const gust::Vec3<double>& f) { rec.push_back({t, x, f}); },
        [](auto&& call) { return call(); });
  auto replay = [&rec](auto scalar, int& bad, int& active) {
    using S = decltype(scalar);
    gust::mpc::MpcConfig<S> cfg = gust::mpc::MpcConfig<S>::hummingbird();
    cfg.soft.enabled = true;
    gust::mpc::SqpSolver<S, 2> sqp(cfg, gust::mpc::SqpOptions<S>{});
    gust::mpc::OcpData<S, 2> data(cfg.N);
    gust_bench::LandingReference<S> ref;
    std::vector<gust::Vec3<double>> u;
    bad = active = 0;
    for (const Sample& smp : rec) {
      const gust::Vec<S, 9> x = smp.x.cast<S>();
      if (sqp.initialized()) sqp.shift(S(0.01) / cfg.Ts, data.a_ext);
      ref.t0 = S(smp.t);
      data.a_ext = smp.f.cast<S>() / cfg.mass;
      for (int k = 0; k <= cfg.N; ++k) data.set_stage(k, ref.reference_at(S(k) * cfg.Ts), x(8), cfg);
      if (!sqp.initialized()) sqp.initialize(data, x);
      const Status sp = sqp.prepare(data), sf = sqp.feedback(x);
      bad += sp != Status::kOk || sf != Status::kOk;
      const auto& sol = sqp.solution();
      bool act = false;
      for (std::size_t k = 1; k < sol.s_lb.size(); ++k)
        act = act || sol.s_lb[k].maxCoeff() > S(0) || sol.s_ub[k].maxCoeff() > S(0);
      active += act;
      u.push_back(sqp.first_input().template cast<double>());
    }
    return u;
  };
  int bad_f = 0, active_f = 0, bad_d = 0, active_d = 0;
  const auto uf = replay(0.0f, bad_f, active_f);
  const auto ud = replay(0.0, bad_d, active_d);
  CHECK(bad_d == 0);
  CHECK(active_d >= 100);  // the slack does work in this sequence
  CHECK(bad_f == 0);
  CHECK(active_f >= active_d - 5);
  std::vector<double> err;
  for (std::size_t i = 0; i < ud.size(); ++i)
    err.push_back(((uf[i] - ud[i]).array().abs() / (1.0 + ud[i].array().abs())).maxCoeff());
  std::sort(err.begin(), err.end());
  INFO("relative input difference float - double: median " << err[err.size() / 2] << ", worst " << err.back());
  CHECK(err[err.size() / 2] < 1e-5);
  CHECK(err.back() < 1e-2);  // a call or two next to a working-set change: 3.5e-3
}
