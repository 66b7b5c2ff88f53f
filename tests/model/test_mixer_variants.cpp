// Mixer tests for the other instantiations: a hexa (N = 6, pseudo-inverse allocation),
// float, and the proof that mix/allocate allocate nothing on the heap.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <random>

#include <Eigen/Dense>

#include "gust/model/mixer.hpp"
#include "gust/model/vehicle.hpp"
#include "helpers/alloc_counter.hpp"
#include "mixer_fixtures.hpp"

template class gust::Mixer<float, 4>;
template class gust::Mixer<double, 6>;

TEST_CASE("hexa: allocation then mixing reproduces the wrench when unsaturated", "[model][mixer]") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(0.1, 0.9);
  {
    const auto p = nonlinear_hexa();
    const gust::Mixer<double, 6> mixer(p);
    const Eigen::Vector4d scale = wrench_scale(p, 11.1);
    double worst = 0;
    for (int k = 0; k < 200; ++k) {
      Eigen::Matrix<double, 6, 1> u;
      // Around hover: the pseudo-inverse allocation of a hexa is not the only solution,
      // and it may saturate where the commands that produced the wrench do not.
      for (int i = 0; i < 6; ++i) u(i) = 0.3 + 0.25 * U(rng);
      gust::MixResult<double, 6> fwd;
      mixer.mix(u, 11.1, fwd);
      gust::AllocationResult<double, 6> a;
      REQUIRE(mixer.allocate(fwd.wrench, 11.1, a) == gust::Status::kOk);
      worst = std::max(worst, ((a.wrench - fwd.wrench).array() / scale.array()).abs().maxCoeff());
    }
    INFO("worst relative wrench error " << worst);
    REQUIRE(worst <= 1e-9);
  }
}


TEST_CASE("hexa and float mixers without a torque model", "[model][mixer][no_torque]") {
  auto p6 = nonlinear_hexa();
  for (auto& m : p6.rotor_map) m = m.without_torque();
  const gust::Mixer<double, 6> hexa(p6);
  REQUIRE(hexa.configured());
  Eigen::Matrix<double, 6, 1> sigma;
  for (int i = 0; i < 6; ++i) sigma(i) = gust::reaction_torque_sign(p6.rotor_spin[static_cast<std::size_t>(i)]);
  const Eigen::Vector4d want(15.0, 0.1, -0.1, 0.0);
  gust::AllocationResult<double, 6> a;
  REQUIRE(hexa.allocate(want, 11.1, a) == gust::Status::kOk);
  REQUIRE(a.wrench.head<3>().isApprox(want.head<3>(), 1e-9));
  REQUIRE(std::abs(sigma.dot(a.thrust_N)) <= 1e-9 * want(0));
  REQUIRE(std::isnan(a.wrench(3)));

  auto pf = gust::hummingbird_700g<float>();
  for (auto& m : pf.rotor_map) m = m.without_torque();
  const gust::Mixer<float, 4> quad_f(pf);
  REQUIRE(quad_f.configured());
  gust::AllocationResult<float, 4> af;
  REQUIRE(quad_f.allocate(Eigen::Vector4f(7.0f, 0.05f, -0.02f, 0.0f), 11.1f, af) == gust::Status::kOk);
  REQUIRE(af.wrench.head<3>().isApprox(Eigen::Vector3f(7.0f, 0.05f, -0.02f), 1e-4f));
  gust::MixResult<float, 4> mf;
  REQUIRE(quad_f.mix(af.command, 11.1f, mf) == gust::Status::kOk);
  REQUIRE(std::isnan(mf.wrench(3)));
}

TEST_CASE("mix and allocate do not allocate on the heap", "[model][mixer][alloc]") {
  REQUIRE(gust_test::counting_operators_installed());
  const gust::Mixer<double, 4> quad(nonlinear_quad_x());
  const gust::Mixer<double, 4> thrust_only(thrust_only_quad_x());
  const gust::Mixer<double, 6> hexa(nonlinear_hexa());
  const gust::Mixer<float, 4> quad_f(gust::hummingbird_700g<float>());
  gust::MixResult<double, 4> m4;
  gust::AllocationResult<double, 4> a4;
  gust::MixResult<double, 6> m6;
  gust::AllocationResult<double, 6> a6;
  gust::AllocationResult<float, 4> af;
  Eigen::Matrix4d J;
  const Eigen::Vector4d unsat(10.0, 0.05, -0.02, 0.01), sat(12.0, 2.0, 1.0, 0.5);
  std::int64_t used = 0;
  {
    gust_test::AllocationGuard counter;
    quad.mix(Eigen::Vector4d::Constant(0.5), 11.1, m4);
    quad.wrench_jacobian(Eigen::Vector4d::Constant(0.5), 11.1, J);
    quad.allocate(unsat, 11.1, a4);
    quad.allocate(sat, 11.1, a4);
    quad.allocate(Eigen::Vector4d::Constant(std::nan("")), 11.1, a4);
    hexa.mix(Eigen::Matrix<double, 6, 1>::Constant(0.4), 11.1, m6);
    hexa.allocate(unsat, 11.1, a6);
    hexa.allocate(sat, 11.1, a6);
    quad_f.allocate(unsat.cast<float>(), 11.1f, af);
    thrust_only.mix(Eigen::Vector4d::Constant(0.5), 11.1, m4);
    thrust_only.allocate(unsat, 11.1, a4);
    thrust_only.allocate(sat, 11.1, a4);
    used = counter.count();
  }
  REQUIRE(used == 0);
  REQUIRE(a6.status == gust::Status::kSaturated);
  REQUIRE(af.status == gust::Status::kOk);
}

TEST_CASE("mixer in float: round trip and saturation", "[model][mixer][float]") {
  const auto p = gust::hummingbird_700g<float>();
  const gust::Mixer<float, 4> mixer(p);
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> U(0.1f, 0.9f);
  float worst = 0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector4f u(U(rng), U(rng), U(rng), U(rng));
    gust::MixResult<float, 4> fwd;
    mixer.mix(u, 11.1f, fwd);
    gust::AllocationResult<float, 4> a;
    REQUIRE(is_ok(mixer.allocate(fwd.wrench, 11.1f, a)));
    worst = std::max(worst, (a.command - u).cwiseAbs().maxCoeff());
  }
  INFO("worst command error (float) " << worst);
  REQUIRE(worst < 1e-4f);
  gust::AllocationResult<float, 4> a;
  REQUIRE(mixer.allocate(Eigen::Vector4f(12.0f, 2.0f, 1.0f, 0.5f), 11.1f, a) == gust::Status::kSaturated);
  REQUIRE(a.command.allFinite());
}
