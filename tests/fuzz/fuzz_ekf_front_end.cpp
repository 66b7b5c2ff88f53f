// libFuzzer target: the EKF front end, gust::DisturbanceEstimator<DisturbanceEkf<double>, 4>
// (operations and invariants: fuzz_estimator.hpp; run: tests/fuzz/run.sh ekf_front_end).
#include "fuzz_estimator.hpp"
#include "gust/estimation/disturbance_ekf.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return gust_fuzz::EstimatorFuzz<gust::DisturbanceEkf<double>, false>::run(data, size);
}
