// Needs C++ exceptions (offline code: simulator); #errors without them.
// The paper's experiments as ready-made scenario definitions (Hentzen et al., §V):
//   (a) weight_drop   — hover, then a 0.1 kg payload on one foot is cut (§V-C, Fig. 6–8);
//   (b) ground_effect — 0.3 m/s along x, 8 cm above a table, across both edges, then hover at
//                       x = 2 m (§V-E, Fig. 10–11);
//   (c) gust_landing  — vertical landing through a fan's jet at 3, 10 or 12 m/s (§V-F, Table I);
//   (d) position_step — a 1 m step in x or z, to tune controllers to an overdamped response with
//                       minimum rise time (§V-F: "both … tuned to achieve an overdamped position
//                       step response with minimum rise time");
// plus plain hover. Geometry not given in the paper (table size, fan placement, descent speed)
// is chosen and documented in docs/simulator.md.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "gust/core/exceptions.hpp"
#include "gust/sim/aerodynamics.hpp"
#include "gust/sim/ground_effect.hpp"
#include "gust/sim/scenario.hpp"

namespace gust::sim {

namespace scenario_geometry {
inline constexpr double kHoverHeight = 1.5;        ///< [m]
inline constexpr double kTableTop = 0.75;          ///< a standard table [m]
inline constexpr double kTableX0 = 0.0, kTableX1 = 1.2;   ///< table extent along the path [m]
inline constexpr double kTableY0 = -0.4, kTableY1 = 0.4;
inline constexpr double kRotorClearance = 0.08;    ///< rotor plane above the table top [m]
inline constexpr double kGroundEffectSpeed = 0.3;  ///< [m/s] (paper)
inline constexpr double kLandingStart = 2.5;       ///< [m]
inline constexpr double kLandingSpeed = 0.4;       ///< descent speed [m/s]
/// The landing path ends this far below the landed CoM height, so that the guidance's arrival
/// slow-down is never reached above the floor; below kLandingHandover the descent is flown in
/// time (LandingReference) and bottoms out at the path's end.
inline constexpr double kLandingUndershoot = 1.0;  ///< [m]
/// Height of the CoM above its landed height at which a landing leaves the path for the
/// timed land-mode descent (LandingReference): above the floor's ground effect (≈ 6 % of the
/// thrust there with the rotor plane 0.33 m up) and below the fan's stream.
inline constexpr double kLandingHandover = 0.25;  ///< [m]
inline constexpr double kJetHeight = 1.25;         ///< fan axis height [m]
/// The fan: outlet diameter and distance of its outlet upstream of the landing spot, calibrated
/// once so that the uncompensated PID lands with the paper's 17 cm at 10 m/s (docs/simulator.md,
/// "Fan jet"); every other configuration and speed uses the same fan. The nominal speed (3, 10,
/// 12 m/s) is the anemometer's reading at the centre of the stream at the outlet; at the landing
/// spot (10.5 outlet diameters downstream) the centreline has decayed to B d / x of it.
inline constexpr double kFanOutletDiameter = 0.4;  ///< [m]
inline constexpr double kFanDistance = 4.2;        ///< [m]
}  // namespace scenario_geometry

namespace detail {
inline RigidBodyState<double> hover_at(const Eigen::Vector3d& p) {
  RigidBodyState<double> s;
  s.p_W = p;
  return s;
}
}  // namespace detail

/// Hover at 1.5 m for `duration` seconds.
inline Scenario<4> hover_scenario(double duration = 30.0, const StateSensorParams& sensor = StateSensorParams::mocap()) {
  Scenario<4> s;
  s.name = "hover";
  s.description = "hover at 1.5 m, no disturbance";
  s.duration_s = duration;
  s.sensor = sensor;
  const Eigen::Vector3d p(0, 0, scenario_geometry::kHoverHeight);
  s.initial = detail::hover_at(p);
  s.reference = [p] { return std::make_unique<StepReference>(p, p, 0.0); };
  return s;
}

/// (a) Weight drop: hover with a 0.1 kg payload at the front-right foot, cut at t_cut.
inline Scenario<4> weight_drop_scenario(const StateSensorParams& sensor = StateSensorParams::mocap(),
                                        double t_cut = 10.0, double duration = 16.0) {
  Scenario<4> s = hover_scenario(duration, sensor);
  s.name = "weight_drop";
  s.description = "hover with 0.1 kg at the front-right foot; payload cut at t_cut";
  s.add_disturbances = [t_cut](Simulator<4>& sim) {
    PayloadDrop::Params p;
    p.t_cut = t_cut;
    sim.add_disturbance(std::make_unique<PayloadDrop>(p));
    sim.add_disturbance(std::make_unique<AerodynamicDrag>());
  };
  return s;
}

/// (b) Ground effect: fly along x at 0.3 m/s with the rotors 8 cm above a table top, across both
/// edges, then hover at x = 2 m.
inline Scenario<4> ground_effect_scenario(const StateSensorParams& sensor = StateSensorParams::mocap()) {
  namespace g = scenario_geometry;
  Scenario<4> s;
  s.name = "ground_effect";
  s.description = "hover 2 s, then 0.3 m/s along x, rotors 8 cm above a table (x in [0, 1.2] m), then hover at x = 2 m";
  s.sensor = sensor;
  // The rotor plane sits rotor_position_B.z above the CoM.
  const double z = g::kTableTop + g::kRotorClearance - s.sim.vehicle.rotor_position_B(2, 0);
  const Eigen::Vector3d start(-1.0, 0.0, z), end(2.0, 0.0, z);
  s.initial = detail::hover_at(start);
  s.duration_s = 2.0 + 3.0 / g::kGroundEffectSpeed + 8.0;
  s.add_disturbances = [](Simulator<4>& sim) {
    sim.add_disturbance(std::make_unique<GroundEffect>(std::initializer_list<Surface>{
        Surface::floor(0.0), Surface::table(g::kTableTop, g::kTableX0, g::kTableX1, g::kTableY0, g::kTableY1)}));
    sim.add_disturbance(std::make_unique<AerodynamicDrag>());
  };
  s.reference = [start, end] {
    return std::make_unique<PathReference>(std::vector<Eigen::Vector3d>{start, end}, g::kGroundEffectSpeed, 2.0);
  };
  return s;
}

/// The last part of a landing as an autopilot's land mode flies it (PX4: a descent at
/// MPC_LAND_SPEED, velocity-controlled, until the land detector trips). Above `z_handover` the
/// path's guidance leads, as for the rest of the flight. Below it, the vertical reference moves
/// down in time at the descent speed from where the path's reference was, and stops at the path's
/// end. A path-following reference is the closest path point, so it waits for the vehicle; that
/// is what the guidance is for in a disturbance, but near the floor the ground effect's cushion
/// can then hold an uncompensated vehicle centimetres up for as long as the controller's
/// integrator needs (the MPC has none) — a timed reference keeps asking for the descent, and the
/// controller's error grows until it pushes through the cushion. Horizontally nothing changes:
/// the reference stays the path's closest point, with its tangent (the MPC's cross-track row).
class LandingReference final : public ReferenceProvider, public ReferenceSource<double> {
 public:
  LandingReference(std::unique_ptr<PathReference> path, double z_handover, double speed, double z_bottom)
      : path_(std::move(path)), z_handover_(z_handover), speed_(speed), z_bottom_(z_bottom) {}
  void reset() override {
    path_->reset();
    landing_ = false;
  }
  Status update(double t, const RigidBodyState<double>& measured) override {
    const Status st = path_->update(t, measured);
    t_ = t;
    if (!landing_ && measured.p_W.z() <= z_handover_) {
      landing_ = true;
      t0_ = t;
      z0_ = path_->source().reference_at(0.0).p_W.z();
    }
    return st;
  }
  const ReferenceSource<double>& source() const override {
    return landing_ ? static_cast<const ReferenceSource<double>&>(*this) : path_->source();
  }
  PositionReference<double> reference_at(double tau) const noexcept override {
    PositionReference<double> r = path_->source().reference_at(0.0);
    const double z = z0_ - speed_ * (t_ - t0_ + (tau > 0.0 ? tau : 0.0));
    r.p_W.z() = z > z_bottom_ ? z : z_bottom_;
    r.v_W.setZero();
    r.a_W.setZero();
    if (z > z_bottom_) r.v_W.z() = -speed_;
    return r;
  }
  bool landing() const noexcept { return landing_; }

 private:
  std::unique_ptr<PathReference> path_;
  double z_handover_, speed_, z_bottom_;
  bool landing_ = false;
  double t_ = 0.0, t0_ = 0.0, z0_ = 0.0;
};

/// (c) Vertical landing through the jet of a fan blowing along +x at `wind_speed` (3, 10, 12 m/s).
inline Scenario<4> gust_landing_scenario(double wind_speed, const StateSensorParams& sensor = StateSensorParams::mocap()) {
  namespace g = scenario_geometry;
  if (!(wind_speed >= 0.0 && wind_speed <= 100.0))
    throw std::invalid_argument("gust_landing_scenario: wind_speed must be in [0, 100] m/s");
  Scenario<4> s;
  s.name = "gust_landing_" + std::to_string(static_cast<int>(std::lround(wind_speed)));
  s.description = "vertical landing at 0.4 m/s from 2.5 m through a fan's round jet (axis at 1.25 m)";
  s.sensor = sensor;
  const double z_land = s.sim.ground_height + s.sim.gear_height;
  const Eigen::Vector3d start(0.0, 0.0, g::kLandingStart), end(0.0, 0.0, z_land - g::kLandingUndershoot);
  s.initial = detail::hover_at(start);
  s.duration_s = 2.0 + (g::kLandingStart - z_land) / g::kLandingSpeed + 4.0;
  s.add_disturbances = [wind_speed](Simulator<4>& sim) {
    FanJet::Params jp;
    jp.exit_W = Eigen::Vector3d(-g::kFanDistance, 0.0, g::kJetHeight);
    jp.direction_W = Eigen::Vector3d::UnitX();
    jp.outlet_diameter = g::kFanOutletDiameter;
    jp.reference_distance = 0.0;  // the anemometer at the centre of the stream, at the outlet
    jp.turbulence_distance = g::kFanDistance;  // the eddies' time scale where the vehicle crosses
    jp.speed = wind_speed;
    sim.add_disturbance(std::make_unique<AerodynamicDrag>(AerodynamicDrag::Params{}, FanJet(jp)));
    sim.add_disturbance(std::make_unique<GroundEffect>(std::initializer_list<Surface>{Surface::floor(0.0)}));
  };
  // Hover 2 s at the start, then follow the vertical path down; the last kLandingHandover in
  // land mode.
  s.reference = [start, end, z_land] {
    return std::make_unique<LandingReference>(
        std::make_unique<PathReference>(std::vector<Eigen::Vector3d>{start, end}, g::kLandingSpeed, 2.0),
        z_land + g::kLandingHandover, g::kLandingSpeed, end.z());
  };
  return s;
}

/// (d) A 1 m position step along `axis` ('x' or 'z') at t = 1 s from hover at 1.5 m; the set
/// point jumps (no preview over an MPC's horizon, StepReference), so PID and MPC see the same step.
inline Scenario<4> position_step_scenario(char axis = 'x', double size = 1.0,
                                          const StateSensorParams& sensor = StateSensorParams::mocap()) {
  if (axis != 'x' && axis != 'z') throw std::invalid_argument("position_step_scenario: axis must be 'x' or 'z'");
  Scenario<4> s = hover_scenario(8.0, sensor);
  s.name = std::string("position_step_") + axis;
  s.description = "1 m position step at t = 1 s";
  const Eigen::Vector3d p0(0, 0, scenario_geometry::kHoverHeight);
  const Eigen::Vector3d p1 = p0 + size * (axis == 'x' ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitZ());
  s.reference = [p0, p1] { return std::make_unique<StepReference>(p0, p1, 1.0, 0.0, /*preview=*/false); };
  return s;
}

/// Names accepted by scenario_by_name (and the gust_sim example).
inline std::vector<std::string> scenario_names() {
  return {"hover", "weight_drop", "ground_effect", "gust_landing_3", "gust_landing_10", "gust_landing_12",
          "position_step_x", "position_step_z"};
}

inline Scenario<4> scenario_by_name(const std::string& name, const StateSensorParams& sensor = StateSensorParams::mocap()) {
  if (name == "hover") return hover_scenario(30.0, sensor);
  if (name == "weight_drop") return weight_drop_scenario(sensor);
  if (name == "ground_effect") return ground_effect_scenario(sensor);
  if (name == "gust_landing_3") return gust_landing_scenario(3.0, sensor);
  if (name == "gust_landing_10") return gust_landing_scenario(10.0, sensor);
  if (name == "gust_landing_12") return gust_landing_scenario(12.0, sensor);
  if (name == "position_step_x") return position_step_scenario('x', 1.0, sensor);
  if (name == "position_step_z") return position_step_scenario('z', 1.0, sensor);
  std::string all;
  for (const auto& n : scenario_names()) all += (all.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown scenario '" + name + "' (one of: " + all + ")");
}

}  // namespace gust::sim
