// Needs C++ exceptions (offline code: simulator); #errors without them.
// Wind for the simulator: the jet of a high-powered fan (the paper's gust experiments, §V-E:
// 3, 10 and 12 m/s measured at the jet centre) with a finite circular cross-section whose speed
// decays across a shear layer at the jet edge, plus seeded turbulence. The profile is the
// top-hat-with-tanh-edge form of a round jet's potential core (Pope, "Turbulent Flows", 2000,
// §5.1); the turbulence is a first-order Dryden process per axis (MIL-F-8785C longitudinal form,
// H(s) = σ √(2L/πU) / (1 + (L/U) s)) under Taylor's frozen-turbulence hypothesis, discretised
// exactly as an AR(1) process.
#pragma once

#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include "gust/core/exceptions.hpp"
#include "gust/core/validate.hpp"
#include "gust/sim/random.hpp"

namespace gust::sim {

class FanJet {
 public:
  struct Params {
    Eigen::Vector3d exit_W = Eigen::Vector3d(-1.5, 0.0, 1.2);   ///< centre of the fan outlet [m]
    Eigen::Vector3d direction_W = Eigen::Vector3d::UnitX();     ///< blowing direction (normalised)
    double speed = 10.0;             ///< mean speed at the jet centre [m/s]
    double radius = 0.4;             ///< core radius, where the speed has fallen to half [m]
    double shear_thickness = 0.08;   ///< edge width (tanh scale) [m]
    double turbulence_intensity = 0.10;  ///< σ_u / U at the centre (fan jets: 5–15 %)
    double length_scale = 0.5;       ///< turbulence integral length scale [m] (≈ fan radius)
    double max_distance = 6.0;       ///< the jet is negligible beyond this axial distance [m]
    Validation validate() const {
      Validation v("fan_jet");
      v.all_finite("exit_W", exit_W).all_finite("direction_W", direction_W);
      v.require(direction_W.norm() > 1e-9, "direction_W", "must be non-zero");
      v.non_negative("speed", speed).positive("radius", radius).positive("shear_thickness", shear_thickness);
      v.in_range("turbulence_intensity", turbulence_intensity, 0.0, 1.0);
      v.positive("length_scale", length_scale).positive("max_distance", max_distance);
      return v;
    }
  };

  explicit FanJet(const Params& p) : p_(validated(p)), dir_(p.direction_W.normalized()) {}

  const Params& params() const noexcept { return p_; }

  /// Mean-profile factor in [0, 1] at world position p (1 on the jet axis, ½ at the radius).
  double profile(const Eigen::Vector3d& p_W) const {
    const Eigen::Vector3d d = p_W - p_.exit_W;
    const double s = d.dot(dir_);
    if (s < 0.0 || s > p_.max_distance) return 0.0;
    const double r = (d - s * dir_).norm();
    return 0.5 * (1.0 - std::tanh((r - p_.radius) / p_.shear_thickness));
  }

  /// Wind velocity at p: mean jet plus turbulence scaled with the local mean speed.
  Eigen::Vector3d wind_W(const Eigen::Vector3d& p_W) const {
    const double k = profile(p_W);
    return k * (p_.speed * dir_ + turbulence_);
  }

  void reset(std::uint64_t seed) {
    rng_ = Random::stream(seed, 0xFA4ull);
    // Start from the stationary distribution, so there is no transient at t = 0.
    for (int i = 0; i < 3; ++i) turbulence_(i) = sigma() * rng_.normal();
  }

  void advance(double dt) {
    if (p_.speed <= 0.0) return;
    const double a = std::exp(-dt * p_.speed / p_.length_scale);
    const double b = std::sqrt(1.0 - a * a) * sigma();
    for (int i = 0; i < 3; ++i) turbulence_(i) = a * turbulence_(i) + b * rng_.normal();
  }

 private:
  double sigma() const { return p_.turbulence_intensity * p_.speed; }

  Params p_;
  Eigen::Vector3d dir_;
  Eigen::Vector3d turbulence_ = Eigen::Vector3d::Zero();
  Random rng_{1};
};

}  // namespace gust::sim
