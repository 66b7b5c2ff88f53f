// Figures of the paper's vehicle (Hentzen et al., §V: a 700 g AscTec-Hummingbird-based
// quadrotor) that more than one stage needs: the vehicle preset (model/vehicle.hpp) and the
// controllers' default actuator limits (control/acceleration_to_attitude.hpp, which the MPC's
// configuration reads too). One definition, so the preset and the controllers cannot drift.
#pragma once

namespace gust {

inline constexpr double kHummingbirdMass = 0.70;  ///< [kg] (paper §V)

}  // namespace gust
