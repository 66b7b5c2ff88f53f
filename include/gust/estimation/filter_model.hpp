// The model concept of gust's generic Kalman filters (Ekf<Model>, Ukf<Model>): what a process
// model and a measurement model supply, the compile-time detection of their optional parts
// (analytic Jacobians, manifold operations, structure hooks), and the small types both filters
// share (measurement masks, update reports, filter configuration). Models are plain structs:
// no base class, no virtual call; a missing optional member selects a generic fallback.
//
// Process model `M` (dimensions are compile-time constants):
//   using Scalar = ...;
//   static constexpr int kStateDim, kInputDim;       // stored state size, input size
//   static constexpr int kTangentDim;                // optional, default kStateDim
//   using State = Vec<Scalar, kStateDim>;            // optional (fixed-size Eigen vectors)
//   using Input = Vec<Scalar, kInputDim>;            // optional
//   State transition(const State& x, const Input& u, Scalar dt) const;       // x_{k+1} = f(x_k, u_k, dt)
//   and one of
//   Tangent process_noise_diagonal(const State&, const Input&, Scalar dt) const;   // Q = diag(q)
//   void process_noise(const State&, const Input&, Scalar dt, Covariance& Q) const;
// optional:
//   void transition_jacobian(const State&, const Input&, Scalar dt, Covariance& F) const;   // ∂f/∂x (tangent)
//   void predict_covariance(const State&, const Input&, Scalar dt, const Covariance& P,
//                           Covariance& P_out) const;   // EKF hook: P_out = F P Fᵀ (the filter
//        caps it and adds Q), exploiting structure; only its lower triangle need be written
//   State boxplus(const State& x, const Tangent& dx) const;      // x ⊞ dx   (both or neither;
//   Tangent boxminus(const State& a, const State& b) const;      // a ⊟ b    default: + and −)
//   Status check_input(const Input& u) const;          // domain check (NaN is always checked)
//   bool saturate(State& x) const;    // clips the state into its domain, true if it did (the
//        step then reports kSaturated); applied after every prediction and update
//   void normalize(State& x, Covariance& P) const;      // canonical form after each step; may
//        apply to P only a congruence D P Dᵀ with D diagonal (scaling rows and columns), which
//        keeps a P whose strict upper triangle is stale valid
//   UKF linear-substructure hook (see ukf.hpp): the transition is affine, with a matrix B that
//   does not depend on the state, in every tangent coordinate except kNonlinearIndices:
//   static constexpr std::array<int, n> kNonlinearIndices;
//   void propagate_linear_covariance(const Mat<L, L>& C, const Input&, Scalar dt,
//                                    Covariance& out) const;   // out = B C Bᵀ (lower triangle
//        at least; C holds the linear coordinates in increasing order)
//
// Measurement model `Z`:
//   static constexpr int kDim;
//   using Measurement = Vec<Scalar, kDim>;           // optional; any type (e.g. a quaternion)
//   Vec<Scalar, kDim> innovation(const State& x, const Measurement& z) const;   // ν = z ⊟ h(x)
//   Vec<Scalar, kDim> noise_variance() const;        // diagonal R, or
//   Mat<Scalar, kDim, kDim> noise_covariance() const;  // full R
// optional:
//   static constexpr std::array<int, kDim> kSelection;   // h selects these tangent coordinates:
//        ν(x ⊞ δ) = ν(x) − δ[kSelection]; with a diagonal R the filters then run sequential
//        scalar updates (no matrix inverse, O(N²) per component)
//   void jacobian(const State& x, Mat<Scalar, kDim, N>& H) const;   // ∂h(x ⊞ δ)/∂δ at δ = 0
//   Scalar gate_threshold() const;                    // χ² gate on the NIS, ≤ 0 or ∞: off
//   Status check(const Measurement& z, MeasurementMask mask) const;   // domain check
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string_view>
#include <type_traits>
#include <utility>

#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"

namespace gust {

/// Bit i set: component i of a measurement is present. Components whose bit is clear are
/// ignored (they may hold NaN).
using MeasurementMask = std::uint32_t;
inline constexpr MeasurementMask kAllComponents = ~MeasurementMask{0};

constexpr bool mask_has(MeasurementMask mask, int i) noexcept { return ((mask >> i) & 1u) != 0u; }

/// What the last measurement update did.
template <typename Scalar>
struct UpdateInfo {
  Status status = Status::kOk;
  Scalar nis = Scalar(0);  ///< normalised innovation squared νᵀ S⁻¹ ν over the used components
  int dof = 0;             ///< number of components used (the χ² degrees of freedom of nis)
  bool gated = false;      ///< rejected by the Mahalanobis gate
};

/// When the filters verify positive definiteness with a Cholesky factorisation. The update
/// always checks its pivots and diagonal; a full factorisation after the prediction sees any
/// loss of definiteness one step later at the cost of one N×N Cholesky per step.
enum class PdCheck : std::uint8_t {
  kNever,         ///< only finiteness and the diagonal are checked
  kAfterPredict,  ///< Cholesky of the predicted covariance (default of the generic filters)
  kAfterUpdate,   ///< Cholesky after every measurement update
  kAlways,        ///< after the prediction and after every update
};

constexpr bool checks_after_predict(PdCheck c) noexcept {
  return c == PdCheck::kAfterPredict || c == PdCheck::kAlways;
}
constexpr bool checks_after_update(PdCheck c) noexcept {
  return c == PdCheck::kAfterUpdate || c == PdCheck::kAlways;
}

/// Covariance-health settings shared by Ekf and Ukf (N = tangent dimension).
template <typename Scalar, int N>
struct FilterConfig {
  /// predict() rejects dt outside (0, max_dt] with kInvalidDt.
  Scalar max_dt = Scalar(1);
  /// Variances are raised to at least these after every update (and after a repair).
  Vec<Scalar, N> variance_floor = Vec<Scalar, N>::Zero();
  /// Variances are capped at these after every prediction (row/column scaled, PD kept).
  Vec<Scalar, N> variance_cap = Vec<Scalar, N>::Constant(std::numeric_limits<Scalar>::max());
  PdCheck pd_check = PdCheck::kAfterPredict;

  Validation validate(std::string_view prefix = "filter") const {
    Validation v(prefix);
    v.positive("max_dt", static_cast<double>(max_dt));
    v.all_non_negative("variance_floor", variance_floor);
    v.all_positive("variance_cap", variance_cap);
    for (int i = 0; i < N && v.ok(); ++i)
      v.require(variance_floor(i) < variance_cap(i), "variance_floor",
                "must be < variance_cap component-wise");
    return v;
  }
};

namespace detail {

// --- type members with defaults ---------------------------------------------------------
template <class M, class = void>
struct tangent_dim_of : std::integral_constant<int, M::kStateDim> {};
template <class M>
struct tangent_dim_of<M, std::void_t<decltype(M::kTangentDim)>>
    : std::integral_constant<int, M::kTangentDim> {};

template <class M, class = void>
struct state_type_of {
  using type = Vec<typename M::Scalar, M::kStateDim>;
};
template <class M>
struct state_type_of<M, std::void_t<typename M::State>> {
  using type = typename M::State;
};

template <class M, class = void>
struct input_type_of {
  using type = Vec<typename M::Scalar, M::kInputDim>;
};
template <class M>
struct input_type_of<M, std::void_t<typename M::Input>> {
  using type = typename M::Input;
};

template <class Z, class Scalar, class = void>
struct measurement_type_of {
  using type = Vec<Scalar, Z::kDim>;
};
template <class Z, class Scalar>
struct measurement_type_of<Z, Scalar, std::void_t<typename Z::Measurement>> {
  using type = typename Z::Measurement;
};

template <class M, class = void>
struct nonlinear_dim_of : std::integral_constant<int, -1> {};
template <class M>
struct nonlinear_dim_of<M, std::void_t<decltype(M::kNonlinearIndices)>>
    : std::integral_constant<int, static_cast<int>(M::kNonlinearIndices.size())> {};

template <class Z, class = void>
struct has_selection : std::false_type {};
template <class Z>
struct has_selection<Z, std::void_t<decltype(Z::kSelection)>> : std::true_type {};

}  // namespace detail

/// Types and capabilities of a process model, resolved at compile time.
template <class M>
struct ModelTraits {
  using Scalar = typename M::Scalar;
  static constexpr int kStateDim = M::kStateDim;
  static constexpr int kTangentDim = detail::tangent_dim_of<M>::value;
  static constexpr int kInputDim = M::kInputDim;
  using State = typename detail::state_type_of<M>::type;
  using Input = typename detail::input_type_of<M>::type;
  using Tangent = Vec<Scalar, kTangentDim>;
  using Covariance = Mat<Scalar, kTangentDim, kTangentDim>;
  static_assert(State::RowsAtCompileTime == kStateDim && State::ColsAtCompileTime == 1,
                "Model::State must be a fixed-size column vector of kStateDim numbers");
  static_assert(Input::RowsAtCompileTime == kInputDim && Input::ColsAtCompileTime == 1,
                "Model::Input must be a fixed-size column vector of kInputDim numbers");
  static_assert(kTangentDim <= kStateDim, "the tangent space cannot be larger than the state");

 private:
  template <class T, class = void>
  struct jac : std::false_type {};
  template <class T>
  struct jac<T, std::void_t<decltype(std::declval<const T&>().transition_jacobian(
                    std::declval<const State&>(), std::declval<const Input&>(),
                    std::declval<Scalar>(), std::declval<Covariance&>()))>> : std::true_type {};
  template <class T, class = void>
  struct pc : std::false_type {};
  template <class T>
  struct pc<T, std::void_t<decltype(std::declval<const T&>().predict_covariance(
                   std::declval<const State&>(), std::declval<const Input&>(),
                   std::declval<Scalar>(), std::declval<const Covariance&>(),
                   std::declval<Covariance&>()))>> : std::true_type {};
  template <class T, class = void>
  struct qd : std::false_type {};
  template <class T>
  struct qd<T, std::void_t<decltype(std::declval<const T&>().process_noise_diagonal(
                   std::declval<const State&>(), std::declval<const Input&>(),
                   std::declval<Scalar>()))>> : std::true_type {};
  template <class T, class = void>
  struct qf : std::false_type {};
  template <class T>
  struct qf<T, std::void_t<decltype(std::declval<const T&>().process_noise(
                   std::declval<const State&>(), std::declval<const Input&>(),
                   std::declval<Scalar>(), std::declval<Covariance&>()))>> : std::true_type {};
  template <class T, class = void>
  struct bp : std::false_type {};
  template <class T>
  struct bp<T, std::void_t<decltype(std::declval<const T&>().boxplus(std::declval<const State&>(),
                                                                     std::declval<const Tangent&>())),
                           decltype(std::declval<const T&>().boxminus(std::declval<const State&>(),
                                                                      std::declval<const State&>()))>>
      : std::true_type {};
  template <class T, class = void>
  struct ci : std::false_type {};
  template <class T>
  struct ci<T, std::void_t<decltype(std::declval<const T&>().check_input(
                   std::declval<const Input&>()))>> : std::true_type {};
  template <class T, class = void>
  struct sat : std::false_type {};
  template <class T>
  struct sat<T, std::void_t<decltype(std::declval<const T&>().saturate(std::declval<State&>()))>>
      : std::true_type {};
  template <class T, class = void>
  struct nm : std::false_type {};
  template <class T>
  struct nm<T, std::void_t<decltype(std::declval<const T&>().normalize(
                   std::declval<State&>(), std::declval<Covariance&>()))>> : std::true_type {};

 public:
  static constexpr bool kHasTransitionJacobian = jac<M>::value;
  static constexpr bool kHasPredictCovariance = pc<M>::value;
  static constexpr bool kHasDiagonalProcessNoise = qd<M>::value;
  static constexpr bool kHasProcessNoise = qf<M>::value;
  static constexpr bool kHasManifold = bp<M>::value;
  static constexpr bool kHasInputCheck = ci<M>::value;
  static constexpr bool kHasNormalize = nm<M>::value;
  static constexpr bool kHasSaturate = sat<M>::value;
  /// Number of tangent coordinates entering the transition nonlinearly (−1: not declared).
  static constexpr int kNonlinearDim = detail::nonlinear_dim_of<M>::value;
  static_assert(kHasDiagonalProcessNoise || kHasProcessNoise,
                "Model must provide process_noise_diagonal(x, u, dt) or process_noise(x, u, dt, Q)");
  static_assert(kHasManifold || kTangentDim == kStateDim,
                "a model whose tangent dimension differs from its state dimension needs boxplus/boxminus");

  static State plus(const M& m, const State& x, const Tangent& dx) {
    if constexpr (kHasManifold) {
      return m.boxplus(x, dx);
    } else {
      (void)m;
      return x + dx;
    }
  }
  /// The model's post-step hooks: clip into the domain (kSaturated if it did), canonicalise.
  static Status finish(const M& m, State& x, typename ModelTraits::Covariance& P) {
    Status s = Status::kOk;
    if constexpr (kHasSaturate) {
      if (m.saturate(x)) s = Status::kSaturated;
    }
    if constexpr (kHasNormalize) m.normalize(x, P);
    (void)m;
    (void)x;
    (void)P;
    return s;
  }
  static Tangent minus(const M& m, const State& a, const State& b) {
    if constexpr (kHasManifold) {
      return m.boxminus(a, b);
    } else {
      (void)m;
      return a - b;
    }
  }
};

/// Types and capabilities of a measurement model Z used with process model M.
template <class Z, class M>
struct MeasurementTraits {
  using Scalar = typename ModelTraits<M>::Scalar;
  using State = typename ModelTraits<M>::State;
  static constexpr int kDim = Z::kDim;
  static constexpr int kTangentDim = ModelTraits<M>::kTangentDim;
  using Measurement = typename detail::measurement_type_of<Z, Scalar>::type;
  using Innovation = Vec<Scalar, kDim>;
  using NoiseCovariance = Mat<Scalar, kDim, kDim>;
  using MeasurementJacobian = Mat<Scalar, kDim, kTangentDim>;
  static_assert(kDim >= 1 && kDim <= 32, "a measurement group has 1 to 32 components (mask bits)");

 private:
  template <class T, class = void>
  struct nv : std::false_type {};
  template <class T>
  struct nv<T, std::void_t<decltype(std::declval<const T&>().noise_variance())>> : std::true_type {};
  template <class T, class = void>
  struct nc : std::false_type {};
  template <class T>
  struct nc<T, std::void_t<decltype(std::declval<const T&>().noise_covariance())>>
      : std::true_type {};
  template <class T, class = void>
  struct jac : std::false_type {};
  template <class T>
  struct jac<T, std::void_t<decltype(std::declval<const T&>().jacobian(
                    std::declval<const State&>(), std::declval<MeasurementJacobian&>()))>>
      : std::true_type {};
  template <class T, class = void>
  struct gt : std::false_type {};
  template <class T>
  struct gt<T, std::void_t<decltype(std::declval<const T&>().gate_threshold())>>
      : std::true_type {};
  template <class T, class = void>
  struct chk : std::false_type {};
  template <class T>
  struct chk<T, std::void_t<decltype(std::declval<const T&>().check(
                    std::declval<const Measurement&>(), std::declval<MeasurementMask>()))>>
      : std::true_type {};

 public:
  static constexpr bool kHasNoiseVariance = nv<Z>::value;
  static constexpr bool kHasNoiseCovariance = nc<Z>::value;
  static constexpr bool kHasJacobian = jac<Z>::value;
  static constexpr bool kHasGate = gt<Z>::value;
  static constexpr bool kHasCheck = chk<Z>::value;
  /// Selection measurement with diagonal R: the filters use sequential scalar updates.
  static constexpr bool kIsSelection = detail::has_selection<Z>::value && kHasNoiseVariance;
  static_assert(kHasNoiseVariance || kHasNoiseCovariance,
                "a measurement model needs noise_variance() or noise_covariance()");

  static NoiseCovariance noise_covariance(const Z& z) {
    if constexpr (kHasNoiseCovariance) {
      return z.noise_covariance();
    } else {
      return z.noise_variance().asDiagonal();
    }
  }
  static Scalar gate(const Z& z) {
    if constexpr (kHasGate) {
      return z.gate_threshold();
    } else {
      (void)z;
      return Scalar(0);
    }
  }
};

/// True when a χ² gate value means "gate on".
template <typename Scalar>
constexpr bool gate_enabled(Scalar threshold) noexcept {
  return threshold > Scalar(0) && threshold < std::numeric_limits<Scalar>::infinity();
}

}  // namespace gust
