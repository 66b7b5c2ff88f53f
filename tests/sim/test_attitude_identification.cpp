// The MPC's attitude model (mpc/model.hpp: first-order φ_ref → φ, θ_ref → θ) against gust's
// simulated attitude loop: the step test of sim/attitude_identification.hpp on the default
// vehicle and attitude controller must give back mpc::ModelParams' default gains and time
// constants (docs/mpc.md, "Attitude model"). A retuned attitude loop or vehicle that changes
// them fails here until the MPC's model is re-identified.
#include <catch2/catch.hpp>

#include "gust/mpc/model.hpp"
#include "gust/sim/attitude_identification.hpp"

TEST_CASE("MPC attitude model matches the identified step response of the simulated attitude loop",
          "[sim][mpc][identification]") {
  const gust::sim::Simulator<4>::Params sim;
  const gust::sim::AttitudeControllerParams att;
  const gust::mpc::ModelParams<double> model;
  for (int axis : {0, 1}) {
    for (double step : {0.05, 0.3}) {  // small and large: the loop is linear over the MPC's range
      gust::sim::AttitudeStepTest t;
      t.axis = axis;
      t.step = step;
      const auto fit = gust::sim::identify_attitude_step<4>(sim, att, t);
      INFO("axis " << axis << ", step " << step << " rad: k " << fit.gain << ", tau " << fit.tau << " s, rms "
                   << fit.rms << " rad");
      CHECK(fit.gain == Approx(axis == 0 ? model.k_roll : model.k_pitch).epsilon(0.01));
      CHECK(fit.tau == Approx(axis == 0 ? model.tau_roll : model.tau_pitch).epsilon(0.03));
      CHECK(fit.rms < 0.1 * step);  // first order is a fair model of the loop
    }
  }
}
