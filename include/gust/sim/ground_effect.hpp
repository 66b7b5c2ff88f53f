// Needs C++ exceptions (offline code: simulator); #errors without them.
// Ground effect over horizontal surfaces with edges (a table top, the floor), per rotor, from
// Cheeseman & Bennett 1955 ("The effect of the ground on a helicopter rotor in forward flight",
// ARC R&M 3021): T_IGE / T_OGE = 1 / (1 − (R / 4z)²) for a rotor of radius R at height z above
// the surface. Each rotor's thrust is raised by that factor weighted by the fraction of its disk
// over the surface (exact disk–strip overlap per axis), so crossing a table edge is a smooth
// ramp over one rotor diameter per rotor, and the uneven thrust gives the pitching torque a real
// vehicle feels at an edge. The extra thrust acts along z_B at each rotor hub.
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

class GroundEffect final : public Disturbance {
 public:
  static constexpr int kMaxSurfaces = 4;

  GroundEffect() = default;
  explicit GroundEffect(std::initializer_list<Surface> surfaces) {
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

  /// Thrust multiplier of one rotor hub at world position p (1 = no ground effect).
  double thrust_factor(const Eigen::Vector3d& hub_W, double radius) const {
    double remaining = 1.0, extra = 0.0;
    for (int k = 0; k < count_; ++k) {
      const Surface& s = surfaces_[k];
      const double z = hub_W.z() - s.height;
      if (z <= 0.0) continue;  // beside or below this surface
      const double frac = disk_fraction_in_interval(hub_W.x(), radius, s.x_min, s.x_max) *
                          disk_fraction_in_interval(hub_W.y(), radius, s.y_min, s.y_max);
      extra += remaining * frac * (cheeseman_bennett_factor(z, radius) - 1.0);
      remaining *= 1.0 - frac;
    }
    return 1.0 + extra;
  }

  void apply(const DisturbanceContext& ctx, Eigen::Vector3d& f_W, Eigen::Vector3d& eta_B) const override {
    const Eigen::Matrix3d R = ctx.state.q_W_B.toRotationMatrix();
    double total = 0.0;
    for (int i = 0; i < ctx.num_rotors; ++i) {
      const Eigen::Vector3d hub_W = ctx.state.p_W + R * ctx.rotor_position_B[i];
      const double df = (thrust_factor(hub_W, ctx.rotor_radius) - 1.0) * ctx.rotor_thrust[i];
      total += df;
      eta_B += ctx.rotor_position_B[i].cross(Eigen::Vector3d(0.0, 0.0, df));
    }
    f_W += R.col(2) * total;
  }

 private:
  std::array<Surface, kMaxSurfaces> surfaces_{};
  int count_ = 0;
};

}  // namespace gust::sim
