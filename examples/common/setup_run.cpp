// The example tools' scenarios and runner (common/setup.hpp): the simulator instantiated once.
#include "common/setup.hpp"
#include "gust/sim/scenarios.hpp"

namespace gust_examples {

gust::sim::Scenario<4> scenario_by_name(const std::string& name, const gust::sim::StateSensorParams& sensor) {
  return gust::sim::scenario_by_name(name, sensor);
}
std::vector<std::string> scenario_names() { return gust::sim::scenario_names(); }
gust::sim::Scenario<4> gust_landing_scenario(double wind_speed) { return gust::sim::gust_landing_scenario(wind_speed); }
gust::sim::Scenario<4> weight_drop_scenario(const gust::sim::StateSensorParams& sensor, double t_cut, double duration) {
  return gust::sim::weight_drop_scenario(sensor, t_cut, duration);
}

gust::sim::RunResult<4> run(const gust::sim::Scenario<4>& scenario, gust::PositionController<double>& controller,
                            gust::sim::EstimatorAdapter<4>* estimator, const gust::sim::RunOptions& opt) {
  return gust::sim::run_scenario<4>(scenario, controller, estimator, opt);
}

}  // namespace gust_examples
