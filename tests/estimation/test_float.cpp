// Every estimation type compiles for float (microcontrollers): explicit instantiation of the
// class templates, and a short run of the member templates (update<Z>) in single precision.
#include <catch2/catch.hpp>

#include "gust/estimation/disturbance_ekf.hpp"
#include "gust/estimation/disturbance_estimator.hpp"
#include "gust/estimation/disturbance_ukf.hpp"
#include "gust/estimation/ekf.hpp"
#include "gust/estimation/ukf.hpp"

template class gust::Ekf<gust::DisturbanceEkfModel<float>>;
template class gust::Ukf<gust::DisturbanceUkfModel<float>>;
template class gust::DisturbanceEkf<float>;
template class gust::DisturbanceEkf<float, true>;
template class gust::DisturbanceUkf<float>;
template class gust::DisturbanceUkf<float, true>;
template struct gust::DisturbanceEkfModel<float>;
template struct gust::DisturbanceUkfModel<float>;
template struct gust::DisturbanceEkfModel<float, true>;
template struct gust::DisturbanceUkfModel<float, true>;
template struct gust::DisturbanceFilterConfig<float>;
template struct gust::VehicleMeasurement<float>;
template struct gust::UkfConfig<float, 18>;
template class gust::DisturbanceEstimator<gust::DisturbanceEkf<float>, 4>;
template class gust::DisturbanceEstimator<gust::DisturbanceUkf<float>, 4>;
template struct gust::DisturbanceEstimatorConfig<float>;

TEST_CASE("disturbance filters run in float", "[estimation][float]") {
  gust::DisturbanceFilterConfig<float> cfg;
  cfg.body.mass = 0.7f;
  cfg.body.inertia = Eigen::Vector3f(0.007f, 0.0075f, 0.012f).asDiagonal();
  cfg.variance_floor = 1e-10f;
  gust::DisturbanceEkf<float> ekf(cfg);
  gust::DisturbanceUkf<float> ukf(cfg);
  const auto z = gust::VehicleMeasurement<float>::from_euler(Eigen::Vector3f(0, 0, 1), Eigen::Vector3f::Zero(),
                                                             Eigen::Vector3f::Zero(), Eigen::Vector3f::Zero());
  REQUIRE(ekf.initialize(z) == gust::Status::kOk);
  REQUIRE(ukf.initialize(z) == gust::Status::kOk);
  // Hovering with 0.5 N less thrust than weight while the position stays put: f_ext_z = +0.5 N.
  const auto u = gust::make_disturbance_input(0.7f * 9.81f - 0.5f, Eigen::Vector3f::Zero().eval());
  for (int k = 0; k < 500; ++k) {
    REQUIRE(ekf.step(u, 0.01f, z) == gust::Status::kOk);
    REQUIRE(ukf.step(u, 0.01f, z) == gust::Status::kOk);
  }
  CHECK(ekf.force()(2) == Approx(0.5f).margin(0.02f));
  CHECK(ukf.force()(2) == Approx(0.5f).margin(0.02f));
  CHECK(ekf.wrench_estimate().valid);
}

TEST_CASE("the front end runs in float on the float mixer", "[estimation][float][frontend]") {
  const auto vehicle = gust::hummingbird_700g<float>();
  gust::DisturbanceEstimator<gust::DisturbanceEkf<float>, 4> est(vehicle);
  const auto z = gust::VehicleMeasurement<float>::from_euler(Eigen::Vector3f(0, 0, 1), Eigen::Vector3f::Zero(),
                                                             Eigen::Vector3f::Zero(), Eigen::Vector3f::Zero());
  // Hover commands at 11.1 V for the vehicle's weight less 0.5 N: f_ext_z = +0.5 N holds it.
  Eigen::Vector4f w(vehicle.weight() - 0.5f, 0, 0, 0);
  gust::Mixer<float, 4>::Allocation a;
  REQUIRE(est.mixer().allocate(w, 11.1f, a) == gust::Status::kOk);
  for (int k = 0; k < 500; ++k) REQUIRE(is_ok(est.step(0.01f * static_cast<float>(k), a.command, 11.1f, z)));
  CHECK(est.health() == gust::EstimatorHealth::kHealthy);
  CHECK(est.estimate().force_W(2) == Approx(0.5f).margin(0.02f));
}
