// Dimensions of the OCP-structured QP solved by gust's own QP layer (HPIPM's "ocp_qp dims"):
// the stage sizes NX (states), NU (inputs) and NG (general constraint rows) are compile-time
// template arguments, so every stage quantity is a fixed-size Eigen object; only the horizon
// N is chosen at run time, once, when a problem, solution or solver is constructed.
#pragma once

#include "gust/core/validate.hpp"

namespace gust::mpc {

template <int NX_, int NU_, int NG_>
struct QpDims {
  static_assert(NX_ >= 1, "a QP stage needs at least one state");
  static_assert(NU_ >= 1, "a QP stage needs at least one input");
  static_assert(NG_ >= 0, "the number of general rows cannot be negative");
  static constexpr int NX = NX_;
  static constexpr int NU = NU_;
  static constexpr int NG = NG_;

  static constexpr int kMaxHorizon = 10000;

  int N = 20;  ///< Horizon: stages 0..N, inputs 0..N-1.

  bool valid() const noexcept { return N >= 1 && N <= kMaxHorizon; }
  /// The horizon buffers are sized with: N, or 1 when N is invalid (an object built from
  /// invalid dims allocates next to nothing and runs nothing).
  int sized_horizon() const noexcept { return valid() ? N : 1; }
  Validation validate() const noexcept {
    Validation v("qp_dims");
    v.require(valid(), "N", "must be in [1, 10000]");
    return v;
  }
};

}  // namespace gust::mpc
