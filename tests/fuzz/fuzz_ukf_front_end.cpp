// libFuzzer target: the UKF front end, gust::DisturbanceEstimator<DisturbanceUkf<double>, 4>
// (operations and invariants: fuzz_estimator.hpp, plus the unit attitude quaternion; run:
// tests/fuzz/run.sh ukf_front_end).
#include "fuzz_estimator.hpp"
#include "gust/estimation/disturbance_ukf.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return gust_fuzz::EstimatorFuzz<gust::DisturbanceUkf<double>, true>::run(data, size);
}
