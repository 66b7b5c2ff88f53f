// The example tools' disturbance estimators and sensor models (common/setup.hpp), compiled once.
#include <stdexcept>

#include "common/setup.hpp"
#include "gust/sim/filter_estimator.hpp"

namespace gust_examples {

gust::sim::StateSensorParams sensor_by_name(const std::string& name) {
  if (name == "mocap") return gust::sim::StateSensorParams::mocap();
  if (name == "gps") return gust::sim::StateSensorParams::gps();
  if (name == "perfect") return gust::sim::StateSensorParams::perfect();
  throw std::invalid_argument("unknown sensor '" + name + "' (one of: mocap, gps, perfect)");
}

gust::DisturbanceFilterConfig<double> estimator_tuning(const gust::sim::StateSensorParams& sensor) {
  return gust::sim::tuning_for(sensor);
}

namespace {
template <class Estimator>
std::unique_ptr<gust::sim::EstimatorAdapter<4>> make_filter(const std::string& name,
                                                            const gust::VehicleParams<double, 4>& vehicle,
                                                            const gust::DisturbanceFilterConfig<double>& tuning,
                                                            std::ostream* record_inputs) {
  auto e = std::make_unique<Estimator>(name, vehicle, tuning);
  if (record_inputs != nullptr) e->record_inputs(record_inputs);
  return e;
}
}  // namespace

std::unique_ptr<gust::sim::EstimatorAdapter<4>> make_estimator(const std::string& name,
                                                               const gust::DisturbanceFilterConfig<double>& tuning,
                                                               const gust::VehicleParams<double, 4>& vehicle,
                                                               std::ostream* record_inputs) {
  if (name == "none") return nullptr;
  if (name == "oracle") return std::make_unique<gust::sim::OracleEstimator<4>>();
  if (name == "ekf") return make_filter<gust::sim::EkfEstimator>(name, vehicle, tuning, record_inputs);
  if (name == "ukf") return make_filter<gust::sim::UkfEstimator>(name, vehicle, tuning, record_inputs);
  throw std::invalid_argument("unknown estimator '" + name + "' (one of: none, oracle, ekf, ukf)");
}

}  // namespace gust_examples
