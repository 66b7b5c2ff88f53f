// Needs C++ exceptions (offline code: simulator); #errors without them.
// Aerodynamic force and torque on the airframe from the air velocity relative to the vehicle:
// quadratic airframe drag ½ ρ C_dA_i |v_r| v_r,i per body axis (Hoerner, "Fluid-Dynamic Drag",
// 1965) from the wind at a centre of pressure offset from the CoM, plus rotor drag linear in the
// relative velocity (Faessler, Franchi & Scaramuzza 2018, "Differential flatness of quadrotor
// dynamics subject to rotor drag", IEEE RA-L 3(2), eq. (4): f_d = −R D Rᵀ v), split equally over
// the rotors, each from the wind and the velocity (v + ω × r) at its own hub, acting there — so
// a jet that covers some rotors more than others also pitches and rolls the vehicle.
// The defaults are chosen for a 700 g Hummingbird-class quadrotor (docs/simulator.md, "Fan jet":
// the steady force a uniform 10 m/s wind gives a vehicle at rest, and the derivation).
#pragma once

#include <optional>

#include "gust/core/exceptions.hpp"
#include "gust/sim/disturbance.hpp"
#include "gust/sim/wind.hpp"

namespace gust::sim {

class AerodynamicDrag final : public Disturbance {
 public:
  struct Params {
    double air_density = 1.225;                                      ///< ISA sea level [kg/m³]
    Eigen::Vector3d cd_area_B = Eigen::Vector3d(0.018, 0.018, 0.05);  ///< C_d·A per body axis [m²]
    Eigen::Vector3d rotor_drag_B = Eigen::Vector3d(0.14, 0.14, 0.0);  ///< D diagonal [N s/m]
    Eigen::Vector3d centre_of_pressure_B = Eigen::Vector3d(0.0, 0.0, 0.02);  ///< airframe drag acts here [m]
    /// Rotor drag acts at the rotor hubs, this far above them along z_B (the hubs come from the
    /// simulator's vehicle; with none, a single rotor at the CoM) [m].
    Eigen::Vector3d rotor_plane_B = Eigen::Vector3d(0.0, 0.0, 0.02);
    Eigen::Vector3d ambient_wind_W = Eigen::Vector3d::Zero();         ///< steady wind [m/s]
    Validation validate() const {
      Validation v("aerodynamic_drag");
      v.positive("air_density", air_density).all_non_negative("cd_area_B", cd_area_B);
      v.all_non_negative("rotor_drag_B", rotor_drag_B).all_finite("centre_of_pressure_B", centre_of_pressure_B);
      v.all_finite("rotor_plane_B", rotor_plane_B).all_finite("ambient_wind_W", ambient_wind_W);
      return v;
    }
  };

  AerodynamicDrag() : AerodynamicDrag(Params{}) {}
  explicit AerodynamicDrag(const Params& p) : p_(validated(p)) {}
  AerodynamicDrag(const Params& p, const FanJet& jet) : p_(validated(p)), jet_(jet) {}

  const char* name() const noexcept override { return "aerodynamic_drag"; }
  const Params& params() const noexcept { return p_; }
  const std::optional<FanJet>& jet() const noexcept { return jet_; }

  Eigen::Vector3d wind_W(const Eigen::Vector3d& p_W) const {
    return jet_ ? Eigen::Vector3d(p_.ambient_wind_W + jet_->wind_W(p_W)) : p_.ambient_wind_W;
  }

  /// Body-frame airframe and rotor drag forces for a relative air velocity v_r (body frame).
  void drag_B(const Eigen::Vector3d& v_rel_B, Eigen::Vector3d& airframe_B, Eigen::Vector3d& rotor_B) const {
    airframe_B = 0.5 * p_.air_density * v_rel_B.norm() * p_.cd_area_B.cwiseProduct(v_rel_B);
    rotor_B = p_.rotor_drag_B.cwiseProduct(v_rel_B);
  }

  void apply(const DisturbanceContext& ctx, Eigen::Vector3d& f_W, Eigen::Vector3d& eta_B) const override {
    const auto& x = ctx.state;
    const Eigen::Quaterniond q_B_W = x.q_W_B.conjugate();
    // Airframe drag from the wind at the centre of pressure.
    const Eigen::Vector3d r_cp = p_.centre_of_pressure_B;
    const Eigen::Vector3d v_cp_W = x.v_W + x.q_W_B * x.omega_B.cross(r_cp);
    const Eigen::Vector3d v_rel_B = q_B_W * (wind_W(x.p_W + x.q_W_B * r_cp) - v_cp_W);
    Eigen::Vector3d air_B, rotor_B;
    drag_B(v_rel_B, air_B, rotor_B);
    Eigen::Vector3d f_B = air_B;
    eta_B += r_cp.cross(air_B);
    // Rotor drag per hub, each from its own relative air velocity.
    const int n = ctx.num_rotors > 0 ? ctx.num_rotors : 1;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d r = (ctx.num_rotors > 0 ? ctx.rotor_position_B[static_cast<std::size_t>(i)]
                                                    : Eigen::Vector3d::Zero()) + p_.rotor_plane_B;
      const Eigen::Vector3d v_hub_W = x.v_W + x.q_W_B * x.omega_B.cross(r);
      const Eigen::Vector3d v_i_B = q_B_W * (wind_W(x.p_W + x.q_W_B * r) - v_hub_W);
      const Eigen::Vector3d f_i = p_.rotor_drag_B.cwiseProduct(v_i_B) / static_cast<double>(n);
      f_B += f_i;
      eta_B += r.cross(f_i);
    }
    f_W += x.q_W_B * f_B;
  }

  void advance(double /*t*/, double dt) override {
    if (jet_) jet_->advance(dt);
  }
  void reset(std::uint64_t seed) override {
    if (jet_) jet_->reset(seed);
  }

 private:
  Params p_;
  std::optional<FanJet> jet_;
};

}  // namespace gust::sim
