// Needs C++ exceptions (offline code: simulator); #errors without them.
// Ground effect over horizontal surfaces with edges (a table top, the floor), per rotor.
//
// Isolated rotor: Cheeseman & Bennett 1955 ("The effect of the ground on a helicopter rotor in
// forward flight", ARC R&M 3021), T_IGE / T_OGE = 1 / (1 − (R / 4z)²) for a rotor of radius R
// at height z above the surface.
// Multirotor: Sanchez-Cuevas, Heredia & Ollero 2017 ("Characterization of the aerodynamic ground
// effect and its influence in multirotor control", Int. J. Aerospace Eng., 1823056, eq. (8))
// measured that a multirotor close to the ground gains far more than the isolated-rotor formula
// says: the wakes of neighbouring rotors meet on the ground and rise as a fountain between them,
// onto the rotors and the fuselage. Their model adds, in the same denominator, one image term per
// neighbouring rotor and one for the body (with an empirical body coefficient K_b):
//   T_IGE / T_OGE = 1 / (1 − (R/4z)² − Σ_j (R²/2) z / (d_j² + 4z²)^{3/2} − 2 K_b R² z / (b² + 4z²)^{3/2})
// with d_j the distance to rotor j and b the rotor's distance from the vehicle's centre (for a
// quadrotor the sum gives their R² z/(d² + 4z²)^{3/2} for the two adjacent rotors and
// (R²/2) z/(2d² + 4z²)^{3/2} for the opposite one).
//
// Partial ground effect (a table edge, Sanchez-Cuevas et al. §4): each rotor's own term is
// weighted by the fraction of its disk over the surface (exact disk–strip overlap per axis), a
// neighbour's term by the fraction of that neighbour's disk (its wake must reach the surface to
// feed the fountain), and the body's term by the vehicle's mean fraction. Crossing an edge is
// then a smooth ramp over the vehicle's footprint, and the uneven thrust gives the pitching
// torque a real vehicle feels at an edge. The extra thrust acts along z_B at each rotor hub.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <stdexcept>

#include "gust/core/exceptions.hpp"
#include "gust/sim/disturbance.hpp"

namespace gust::sim {

struct Surface {
  double height = 0.0;  ///< z of the surface [m]
  double x_min = -std::numeric_limits<double>::infinity();
  double x_max = std::numeric_limits<double>::infinity();
  double y_min = -std::numeric_limits<double>::infinity();
  double y_max = std::numeric_limits<double>::infinity();

  static Surface floor(double z = 0.0) {
    Surface s;
    s.height = z;
    return s;
  }
  static Surface table(double top, double x0, double x1, double y0, double y1) {
    Surface s;
    s.height = top;
    s.x_min = x0;
    s.x_max = x1;
    s.y_min = y0;
    s.y_max = y1;
    return s;
  }
};

/// Cheeseman–Bennett thrust ratio at height z for radius R; z is clamped to ≥ R/2, where the
/// formula (1.33 there) stops being meaningful and the vehicle is effectively on the surface.
inline double cheeseman_bennett_factor(double z, double radius) {
  const double zc = std::max(z, 0.5 * radius);
  const double r = radius / (4.0 * zc);
  return 1.0 / (1.0 - r * r);
}

/// Fraction of a disk (centre c, radius R) whose coordinate lies in [lo, hi]: the normalised
/// circular-segment area F(u) = ½ + (u√(1−u²) + asin u)/π evaluated at both ends.
inline double disk_fraction_in_interval(double c, double radius, double lo, double hi) {
  const auto F = [&](double bound) {
    if (std::isinf(bound)) return bound > 0 ? 1.0 : 0.0;
    double u = (bound - c) / radius;
    u = std::max(-1.0, std::min(1.0, u));
    return 0.5 + (u * std::sqrt(1.0 - u * u) + std::asin(u)) / M_PI;
  };
  return std::max(0.0, F(hi) - F(lo));
}

/// One image term of Sanchez-Cuevas et al.'s multirotor model: a wake landing a horizontal
/// distance `d` away, seen by a rotor of radius R at height z: R² z / (d² + 4z²)^{3/2}. The
/// height is clamped as in cheeseman_bennett_factor.
inline double ground_image_term(double z, double radius, double d) {
  const double zc = std::max(z, 0.5 * radius);
  const double s = d * d + 4.0 * zc * zc;
  return radius * radius * zc / (s * std::sqrt(s));
}

class GroundEffect final : public Disturbance {
 public:
  static constexpr int kMaxSurfaces = 4;

  struct Params {
    /// Add the multirotor terms (neighbouring rotors, body) to the isolated-rotor formula.
    bool multirotor = true;
    /// Sanchez-Cuevas et al.'s empirical body coefficient K_b. It lumps the fuselage's shape and
    /// size, so it belongs to one airframe; calibrated once for the paper's vehicle: the middle
    /// of the range in which the uncompensated PID of docs/control.md, crossing the table of
    /// ground_effect_scenario, overshoots by the paper's 5–10 cm and the EKF-compensated one
    /// stays within the paper's 2.5 cm (docs/simulator.md, "Ground effect", has the calibration).
    double body_coefficient = 2.45;
    /// Floor of the model's denominator: the image sums grow without bound as z → 0, where the
    /// vehicle sits on the surface anyway; the floor caps the thrust ratio at 1 / floor.
    double min_denominator = 0.25;
  };

  GroundEffect() = default;
  explicit GroundEffect(std::initializer_list<Surface> surfaces) : GroundEffect(surfaces, Params{}) {}
  GroundEffect(std::initializer_list<Surface> surfaces, const Params& params) : p_(params) {
    for (const auto& s : surfaces) add_surface(s);
  }
  void add_surface(const Surface& s) {
    if (count_ >= kMaxSurfaces) throw std::invalid_argument("ground_effect: at most 4 surfaces");
    // Kept sorted by height, highest first: a higher surface shadows the ones below it.
    int i = count_++;
    while (i > 0 && surfaces_[i - 1].height < s.height) {
      surfaces_[i] = surfaces_[i - 1];
      --i;
    }
    surfaces_[i] = s;
  }
  const char* name() const noexcept override { return "ground_effect"; }
  const Params& params() const noexcept { return p_; }

  /// Thrust multiplier of an isolated rotor hub at world position p (1 = no ground effect):
  /// Cheeseman–Bennett weighted by the disk's fraction over each surface.
  double thrust_factor(const Eigen::Vector3d& hub_W, double radius) const {
    double remaining = 1.0, extra = 0.0;
    for (int k = 0; k < count_; ++k) {
      const Surface& s = surfaces_[k];
      const double z = hub_W.z() - s.height;
      if (z <= 0.0) continue;  // beside or below this surface
      const double frac = fraction_over(s, hub_W, radius);
      extra += remaining * frac * (cheeseman_bennett_factor(z, radius) - 1.0);
      remaining *= 1.0 - frac;
    }
    return 1.0 + extra;
  }

  /// Thrust multipliers of all rotors of a vehicle (hubs in world frame, `centre_W` the
  /// vehicle's centre): the multirotor model above, or thrust_factor per rotor without it.
  template <std::size_t N>
  void thrust_factors(const std::array<Eigen::Vector3d, N>& hub_W, int num_rotors, const Eigen::Vector3d& centre_W,
                      double radius, std::array<double, N>& factor) const {
    std::array<double, N> remaining{}, frac{};
    for (int i = 0; i < num_rotors; ++i) {
      remaining[i] = 1.0;
      factor[i] = 1.0;
    }
    for (int k = 0; k < count_; ++k) {
      const Surface& s = surfaces_[k];
      double mean_frac = 0.0;
      for (int i = 0; i < num_rotors; ++i) {
        // A hub beside or below this surface takes nothing from it.
        frac[i] = hub_W[i].z() > s.height ? fraction_over(s, hub_W[i], radius) : 0.0;
        mean_frac += frac[i] / num_rotors;
      }
      for (int i = 0; i < num_rotors; ++i) {
        if (frac[i] <= 0.0) continue;
        const double z = hub_W[i].z() - s.height;
        const double own = radius / (4.0 * std::max(z, 0.5 * radius));
        double denom = 1.0 - own * own;
        if (p_.multirotor) {
          for (int j = 0; j < num_rotors; ++j) {
            if (j == i) continue;
            const double d = (hub_W[j] - hub_W[i]).template head<2>().norm();
            denom -= 0.5 * frac[j] * ground_image_term(z, radius, d);
          }
          const double b = (hub_W[i] - centre_W).template head<2>().norm();
          denom -= 2.0 * p_.body_coefficient * mean_frac * ground_image_term(z, radius, b);
        }
        factor[i] += remaining[i] * frac[i] * (1.0 / std::max(denom, p_.min_denominator) - 1.0);
        remaining[i] *= 1.0 - frac[i];
      }
    }
  }

  void apply(const DisturbanceContext& ctx, Eigen::Vector3d& f_W, Eigen::Vector3d& eta_B) const override {
    const Eigen::Matrix3d R = ctx.state.q_W_B.toRotationMatrix();
    std::array<Eigen::Vector3d, kMaxRotors> hub_W;
    hub_W.fill(Eigen::Vector3d::Zero());
    std::array<double, kMaxRotors> factor{};
    for (int i = 0; i < ctx.num_rotors; ++i) hub_W[i] = ctx.state.p_W + R * ctx.rotor_position_B[i];
    thrust_factors(hub_W, ctx.num_rotors, ctx.state.p_W, ctx.rotor_radius, factor);
    double total = 0.0;
    for (int i = 0; i < ctx.num_rotors; ++i) {
      const double df = (factor[i] - 1.0) * ctx.rotor_thrust[i];
      total += df;
      eta_B += ctx.rotor_position_B[i].cross(Eigen::Vector3d(0.0, 0.0, df));
    }
    f_W += R.col(2) * total;
  }

 private:
  static double fraction_over(const Surface& s, const Eigen::Vector3d& hub_W, double radius) {
    return disk_fraction_in_interval(hub_W.x(), radius, s.x_min, s.x_max) *
           disk_fraction_in_interval(hub_W.y(), radius, s.y_min, s.y_max);
  }

  Params p_{};
  std::array<Surface, kMaxSurfaces> surfaces_{};
  int count_ = 0;
};

}  // namespace gust::sim
