// Exact minimisation of a convex piecewise quadratic phi(t) along a segment t in [0, 1], for
// the active-set QP's globalization (active_set.hpp). phi' is continuous and piecewise linear,
// with breakpoints (where a penalty side of al_penalty.hpp changes its piece); the
// breakpoints are sorted and swept for the first root of phi', with an Armijo test on the
// full step (semismooth Newton with exact line search, as in QPALM, Hermans et al. 2022).
#pragma once

#include <algorithm>
#include <cstddef>
#include <utility>
#include <vector>

#include "gust/core/assert.hpp"

namespace gust::mpc::detail {

template <typename Scalar>
class BreakpointLineSearch {
 public:
  /// Room for `max_breaks` breakpoints (allocated here, once).
  explicit BreakpointLineSearch(std::size_t max_breaks) : breaks_(max_breaks) {}

  /// Heap memory held.
  std::size_t heap_bytes() const noexcept { return breaks_.size() * sizeof(Break); }

  void start() noexcept { nb_ = 0; }

  /// A breakpoint at step t > 0 where phi'' changes by dh.
  void push(Scalar t, Scalar dh) noexcept {
    GUST_ASSERT(nb_ < breaks_.size(), "line search: more breakpoints than two per one-sided constraint");
    if (nb_ < breaks_.size()) breaks_[nb_++] = Break(t, dh);
  }

  /// The step, given phi'(0) = g and phi''(0+) = h: 1 when the full step decreases phi enough
  /// (or the direction is not a descent direction, by rounding), otherwise the exact
  /// minimiser along the segment.
  Scalar minimize(Scalar g, Scalar h) noexcept {
    if (!(g < Scalar(0))) return Scalar(1);
    std::sort(breaks_.begin(), breaks_.begin() + static_cast<std::ptrdiff_t>(nb_));
    // Sweep phi' along the sorted breakpoints for its first root t*, and integrate it over
    // [0, 1] for phi(1) - phi(0) on the way.
    const Scalar g0 = g;
    Scalar t(0), t_star(-1), dphi1(0);
    bool have_dphi1 = false;
    auto advance = [&](Scalar tb) {
      // Root of g + h (t' - t) on (t, tb]?
      if (t_star < Scalar(0) && h > Scalar(0) && g + h * (tb - t) >= Scalar(0)) t_star = t - g / h;
      if (!have_dphi1 && tb >= Scalar(1)) {
        const Scalar d1 = Scalar(1) - t;
        dphi1 += g * d1 + Scalar(0.5) * h * d1 * d1;
        have_dphi1 = true;
      } else if (!have_dphi1) {
        const Scalar d1 = tb - t;
        dphi1 += g * d1 + Scalar(0.5) * h * d1 * d1;
      }
      g += h * (tb - t);
      t = tb;
    };
    for (std::size_t b = 0; b < nb_ && (t_star < Scalar(0) || !have_dphi1); ++b) {
      advance(breaks_[b].first);
      h += breaks_[b].second;
    }
    if (t_star < Scalar(0) || !have_dphi1) advance(std::max(t, Scalar(1)) + (h > Scalar(0) ? -g / h : Scalar(0)) + Scalar(1));
    // Armijo test on the full step, else the exact minimiser.
    if (dphi1 <= Scalar(1e-4) * g0) return Scalar(1);
    return t_star > Scalar(0) ? t_star : Scalar(1);
  }

 private:
  using Break = std::pair<Scalar, Scalar>;  // (step, slope change)
  std::vector<Break> breaks_;
  std::size_t nb_ = 0;
};

}  // namespace gust::mpc::detail
