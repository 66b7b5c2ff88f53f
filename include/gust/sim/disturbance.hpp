// Needs C++ exceptions (offline code: simulator); #errors without them.
// The simulator's disturbance interface and the elementary disturbances: each module returns a
// force (world frame, at the centre of mass) and a torque (body frame, about the centre of mass)
// on the airframe. Modules are evaluated at every RK4 stage with the stage state (so velocity-
// dependent drag is integrated consistently); random processes advance once per truth step.
// Their sum is the "external wrench" the estimators of the paper (§III) are meant to recover.
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/core/types.hpp"
#include "gust/core/exceptions.hpp"
#include "gust/core/validate.hpp"
#include "gust/model/rigid_body.hpp"

namespace gust::sim {

inline constexpr int kMaxRotors = 8;

/// What a disturbance may look at: time, truth state, and the rotors (ground effect needs them).
struct DisturbanceContext {
  double t = 0.0;
  RigidBodyState<double> state;
  int num_rotors = 0;
  std::array<Eigen::Vector3d, kMaxRotors> rotor_position_B{};  ///< rotor hubs, body frame [m]
  std::array<double, kMaxRotors> rotor_thrust{};               ///< present rotor thrusts [N]
  double rotor_radius = 0.1;                                   ///< propeller radius [m]
};

class Disturbance {
 public:
  virtual ~Disturbance() = default;
  virtual const char* name() const noexcept = 0;
  /// Adds this module's force (world) and torque (body) to the accumulators.
  virtual void apply(const DisturbanceContext& ctx, Eigen::Vector3d& f_W, Eigen::Vector3d& eta_B) const = 0;
  /// Advances internal random processes to t + dt (once per truth step).
  virtual void advance(double /*t*/, double /*dt*/) {}
  /// Restarts internal random processes from a seed.
  virtual void reset(std::uint64_t /*seed*/) {}
};

/// A force and torque that are off before t_on, ramp linearly to full over `ramp_s` (0 = step),
/// and stay until t_off. Covers the constant, step and ramp disturbances.
class ProfileWrench final : public Disturbance {
 public:
  struct Params {
    Eigen::Vector3d force_W = Eigen::Vector3d::Zero();
    Eigen::Vector3d torque_B = Eigen::Vector3d::Zero();
    double t_on = 0.0;
    double ramp_s = 0.0;
    double t_off = 1e300;
    Validation validate() const {
      Validation v("profile_wrench");
      v.all_finite("force_W", force_W).all_finite("torque_B", torque_B);
      v.finite("t_on", t_on).non_negative("ramp_s", ramp_s);
      v.require(t_off >= t_on, "t_off", "must be >= t_on");
      return v;
    }
  };
  explicit ProfileWrench(const Params& p) : p_(validated(p)) {}
  static ProfileWrench constant(const Eigen::Vector3d& f_W, const Eigen::Vector3d& eta_B = Eigen::Vector3d::Zero()) {
    Params p;
    p.force_W = f_W;
    p.torque_B = eta_B;
    p.t_on = -1e300;
    return ProfileWrench(p);
  }
  const char* name() const noexcept override { return "profile_wrench"; }
  double gain(double t) const {
    if (t < p_.t_on || t >= p_.t_off) return 0.0;
    if (p_.ramp_s <= 0.0) return 1.0;
    const double g = (t - p_.t_on) / p_.ramp_s;
    return g > 1.0 ? 1.0 : g;
  }
  void apply(const DisturbanceContext& ctx, Eigen::Vector3d& f_W, Eigen::Vector3d& eta_B) const override {
    const double g = gain(ctx.t);
    f_W += g * p_.force_W;
    eta_B += g * p_.torque_B;
  }

 private:
  Params p_;
};

/// A payload of mass m hanging at r_B (e.g. one foot of the landing gear) until it is cut at
/// t_cut — the weight-drop experiment of the paper (§V-C, 0.1 kg at the upper-right foot). Its
/// weight is an external force m g (world) at r_B, hence the torque r_B × (R_B_W m g) about the
/// centre of mass. The payload's inertia is neglected (0.1 kg at 0.2 m adds < 0.004 kg m²).
class PayloadDrop final : public Disturbance {
 public:
  struct Params {
    double mass_kg = 0.1;
    Eigen::Vector3d r_B = Eigen::Vector3d(0.12, -0.12, -0.08);  ///< front-right foot, below the CoM
    double t_cut = 5.0;
    Validation validate() const {
      Validation v("payload_drop");
      v.non_negative("mass_kg", mass_kg).all_finite("r_B", r_B).finite("t_cut", t_cut);
      return v;
    }
  };
  explicit PayloadDrop(const Params& p) : p_(validated(p)) {}
  const char* name() const noexcept override { return "payload_drop"; }
  const Params& params() const noexcept { return p_; }
  bool attached(double t) const noexcept { return t < p_.t_cut; }
  void apply(const DisturbanceContext& ctx, Eigen::Vector3d& f_W, Eigen::Vector3d& eta_B) const override {
    if (!attached(ctx.t)) return;
    const Eigen::Vector3d w_W(0.0, 0.0, -p_.mass_kg * kGravity);
    f_W += w_W;
    eta_B += p_.r_B.cross(ctx.state.q_W_B.conjugate() * w_W);
  }

 private:
  Params p_;
};

}  // namespace gust::sim
