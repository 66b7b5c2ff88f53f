// The example tools' position controllers (common/setup.hpp), compiled once.
#include <stdexcept>

#include "common/setup.hpp"
#include "gust/control/pid.hpp"
#include "gust/mpc/mpc_controller.hpp"

namespace gust_examples {

std::unique_ptr<gust::PositionController<double>> make_controller(const std::string& name, bool feedforward) {
  if (name == "pid") {
    gust::PidPositionController<double>::Config c;
    c.disturbance_feedforward = feedforward;
    return std::make_unique<gust::PidPositionController<double>>(c);
  }
  if (name == "mpc_slack") {
    auto c = gust::mpc::SoftMpcController<double>::default_config();
    c.disturbance_feedforward = feedforward;
    return std::make_unique<gust::mpc::SoftMpcController<double>>(c);
  }
  if (name == "mpc") {
    gust::mpc::MpcControllerConfig<double> c;
    c.disturbance_feedforward = feedforward;
    return std::make_unique<gust::mpc::MpcController<double>>(c);
  }
  throw std::invalid_argument("unknown controller '" + name + "' (one of: pid, mpc, mpc_slack)");
}

}  // namespace gust_examples
