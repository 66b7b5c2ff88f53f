// Float instantiation (microcontrollers): every member of the MPC's public types compiles for
// float, explicitly instantiated in this one file, and the float controller and QP solver run.
#include <catch2/catch.hpp>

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
