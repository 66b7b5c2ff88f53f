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


TEST_CASE("mix and allocate do not allocate on the heap", "[model][mixer][alloc]") {
  REQUIRE(gust_test::counting_operators_installed());
  const gust::Mixer<double, 4> quad(nonlinear_quad_x());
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
