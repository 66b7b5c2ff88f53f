// Issue 10's user file: a flight-stack translation unit that includes the disturbance-estimator
// front end and steps both filters (EKF and UKF) on the 700 g preset.
#include <gust/estimation/disturbance_estimator.hpp>
#include <gust/estimation/disturbance_ekf.hpp>
#include <gust/estimation/disturbance_ukf.hpp>
#include <cstdio>
template <class F> double run() {
  auto veh = gust::hummingbird_700g<double>();
  gust::DisturbanceEstimator<F, 4> est(veh);
  typename gust::DisturbanceEstimator<F, 4>::Commands u; u.setConstant(0.5);
  auto z = gust::VehicleMeasurement<double>::from_euler(gust::Vec3<double>::Zero(),
      gust::Vec3<double>::Zero(), gust::Vec3<double>::Zero(), gust::Vec3<double>::Zero());
  for (int k = 0; k < 100; ++k) est.step(0.01 * k, u, 11.1, z);
  return est.estimate().force_W.z();
}
int main() { std::printf("%g %g\n", run<gust::DisturbanceEkf<double>>(), run<gust::DisturbanceUkf<double>>()); }
