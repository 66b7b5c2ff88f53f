// The MPC's nonlinear program split as acados splits it (GUIDE.md): dims, problem data (in:
// references, the external force, the cross-track tangents), solution (out: trajectories,
// slacks, statistics), each sized once at construction; the options are in options.hpp. The NLP itself is
//   min  Σ_{k<N} ‖x_k − x_ref,k‖²_Q + ‖u_k − u_ref,k‖²_R + ‖x_N − x_ref,N‖²_P
//        + Σ_{k=1..N} Σ_rows w_lin (s_lb + s_ub) + w_quad (s_lb² + s_ub²)
//   s.t. x_0 = x̂_0,  x_{k+1} = F(x_k, u_k)  (RK4, model.hpp),  u_lb ≤ u_k ≤ u_ub,
//        lo_k − s_lb ≤ C_k p_k ≤ hi_k + s_ub,  s ≥ 0  (NG = 2 cross-track rows, k = 1..N).
#pragma once

#include <cmath>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "gust/control/controller.hpp"
#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/mpc/config.hpp"
#include "gust/mpc/cost.hpp"
#include "gust/mpc/model.hpp"

namespace gust::mpc {

/// Dimensions: NX = 9, NU = 3 fixed; NG = 2 with the soft cross-track constraint, else 0.
template <int NG_>
struct OcpDims {
  static_assert(NG_ == 0 || NG_ == 2, "the MPC has 0 or 2 general (cross-track) rows");
  static constexpr int NX = kNx;
  static constexpr int NU = kNu;
  static constexpr int NG = NG_;
  static constexpr int kMaxHorizon = 10000;
  int N = 20;
  bool valid() const noexcept { return N >= 1 && N <= kMaxHorizon; }
  /// The horizon buffers are sized with: N, or 1 when N is invalid (an object built from
  /// invalid dims allocates next to nothing and runs nothing).
  int sized_horizon() const noexcept { return valid() ? N : 1; }
  Validation validate() const noexcept {
    Validation v("ocp_dims");
    v.require(valid(), "N", "must be in [1, 10000]");
    return v;
  }
};

/// Cross-track rows at one stage: e = (I − t tᵀ)(p − p_ref), rows x and y, so
/// C = (I − t tᵀ)(0:2, :) acting on p and lo/hi = C p_ref ∓ e_max. A zero or non-finite tangent
/// constrains the plain position error (t = 0).
template <typename Scalar>
struct CrossTrackRows {
  Mat<Scalar, 2, 3> C = Mat<Scalar, 2, 3>::Zero();
  Vec<Scalar, 2> lo = Vec<Scalar, 2>::Zero();
  Vec<Scalar, 2> hi = Vec<Scalar, 2>::Zero();
};

template <typename Scalar>
CrossTrackRows<Scalar> cross_track_rows(const Vec3<Scalar>& tangent, const Vec3<Scalar>& p_ref,
                                        Scalar e_max) noexcept {
  CrossTrackRows<Scalar> r;
  const Scalar n = tangent.norm();
  Vec3<Scalar> t = Vec3<Scalar>::Zero();
  if (std::isfinite(n) && n > Scalar(1e-6)) t = divided(tangent, n);
  const Mat3<Scalar> M = Mat3<Scalar>::Identity() - t * t.transpose();
  r.C = M.template topRows<2>();
  const Vec<Scalar, 2> c = r.C * p_ref;
  r.lo = c.array() - e_max;
  r.hi = c.array() + e_max;
  return r;
}

/// Problem data (in), filled before every call: references for stages 0..N (u_ref 0..N−1),
/// the external acceleration a_ext = f_ext / m (constant over the horizon) and, for NG = 2,
/// the cross-track rows of stages 1..N.
template <typename Scalar, int NG>
struct OcpData {
  using VecX = Vec<Scalar, kNx>;
  using VecU = Vec<Scalar, kNu>;

  /// Never throws: from an invalid N the data is sized for N = 1, configured() is false and
  /// the solvers reject it with Status::kInvalidConfig.
  explicit OcpData(const OcpDims<NG>& dims)
      : x_ref(static_cast<size_t>(dims.sized_horizon() + 1), VecX::Zero()),
        u_ref(static_cast<size_t>(dims.sized_horizon()), VecU(Scalar(kGravity), Scalar(0), Scalar(0))),
        rows(NG > 0 ? static_cast<size_t>(dims.sized_horizon() + 1) : 0u),
        dims_(dims) {}
  explicit OcpData(int N) : OcpData(OcpDims<NG>{N}) {}

  static Validation validate(const OcpDims<NG>& dims) noexcept { return dims.validate(); }
  bool configured() const noexcept { return dims_.valid(); }
  Validation validation() const noexcept { return dims_.validate(); }

  int horizon() const noexcept { return static_cast<int>(u_ref.size()); }

  /// Stage k's references from a guidance sample (steady-state feed-forward, cost.hpp) and,
  /// for NG = 2, its cross-track rows. No allocation; a k outside 0..horizon() is ignored.
  void set_stage(int k, const PositionReference<Scalar>& ref, Scalar yaw,
                 const MpcConfig<Scalar>& cfg) noexcept {
    if (k < 0 || k > horizon()) return;
    const StageReference<Scalar> r = steady_state_reference(ref, a_ext, yaw, cfg);
    x_ref[static_cast<size_t>(k)] = r.x;
    if (k < horizon()) u_ref[static_cast<size_t>(k)] = r.u;
    if constexpr (NG > 0) rows[static_cast<size_t>(k)] = cross_track_rows(ref.tangent_W, ref.p_W, cfg.soft.e_max);
  }

  /// True when every number the NLP reads is finite.
  bool all_finite() const noexcept {
    bool ok = gust::all_finite(a_ext);
    for (const auto& v : x_ref) ok = ok && gust::all_finite(v);
    for (const auto& v : u_ref) ok = ok && gust::all_finite(v);
    for (const auto& r : rows) ok = ok && gust::all_finite(r.C) && gust::all_finite(r.lo) && gust::all_finite(r.hi);
    return ok;
  }

  std::vector<VecX> x_ref;
  std::vector<VecU> u_ref;
  std::vector<CrossTrackRows<Scalar>> rows;  ///< empty for NG = 0; stage 0's is unused
  Vec3<Scalar> a_ext = Vec3<Scalar>::Zero();

 private:
  OcpDims<NG> dims_;  // as given, for configured() and validation()
};

enum class SqpMode : std::uint8_t {
  kRealTimeIteration,  ///< one Gauss–Newton SQP iteration per call, split prepare()/feedback()
  kFull,               ///< SQP to the KKT tolerance with an ℓ1-merit Armijo line search
};

/// Which output a call produced.
enum class FallbackKind : std::uint8_t {
  kNone,              ///< the solution of this call
  kShiftedPrevious,   ///< the last accepted solution, advanced by the time since it was computed
  kHover,             ///< level hover (no usable previous solution)
};

template <typename Scalar = double>
struct SqpStats {
  Status status = Status::kNotInitialized;
  Status qp_status = Status::kNotInitialized;  ///< status of the last QP
  FallbackKind fallback = FallbackKind::kNone;
  int iterations = 0;         ///< SQP iterations (QP solves) of this call
  int qp_iterations = 0;      ///< QP iterations summed over the call
  int line_search_trials = 0; ///< rejected trial steps summed over the call
  bool converged = false;     ///< full SQP: KKT tolerance met
  /// NLP KKT residuals (∞-norms): full SQP at the returned iterate; RTI at the linearisation
  /// point of prepare(), without the initial-value gap (x̂_0 is not known there).
  Scalar kkt_stat = Scalar(0), kkt_eq = Scalar(0), kkt_ineq = Scalar(0), kkt_dual = Scalar(0),
         kkt_comp = Scalar(0);
  Scalar objective = Scalar(0);  ///< J at the last linearisation point
  Scalar merit_penalty = Scalar(0);
  Scalar kkt() const noexcept {
    using std::max;
    return max(max(max(kkt_stat, kkt_eq), max(kkt_ineq, kkt_comp)), kkt_dual);
  }
};

/// The NLP iterate (out): states 0..N, inputs 0..N−1, slacks 0..N (zero at stage 0 and for NG = 0).
template <typename Scalar, int NG>
struct OcpSolution {
  using VecX = Vec<Scalar, kNx>;
  using VecU = Vec<Scalar, kNu>;
  using VecG = Vec<Scalar, NG>;
  /// Sized for N = 1 when N is invalid (see OcpDims::sized_horizon()).
  explicit OcpSolution(int N)
      : x(static_cast<size_t>(OcpDims<NG>{N}.sized_horizon() + 1), VecX::Zero()),
        u(static_cast<size_t>(OcpDims<NG>{N}.sized_horizon()), VecU::Zero()),
        s_lb(static_cast<size_t>(OcpDims<NG>{N}.sized_horizon() + 1), VecG::Zero()),
        s_ub(static_cast<size_t>(OcpDims<NG>{N}.sized_horizon() + 1), VecG::Zero()) {}
  int horizon() const noexcept { return static_cast<int>(u.size()); }
  std::vector<VecX> x;
  std::vector<VecU> u;
  std::vector<VecG> s_lb, s_ub;
  SqpStats<Scalar> stats;
};

}  // namespace gust::mpc
