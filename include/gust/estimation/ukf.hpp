// Generic unscented Kalman filter Ukf<Model> on a manifold (paper §III-B: the standard UKF
// equations of Simon 2006 / Julier & Uhlmann, with the attitude handled as in Crassidis &
// Markley 2003 and Tagliabue et al. 2017: the mean lives on the manifold, sigma points are
// x̄ ⊞ δ_i in the tangent chart, and propagated points are compared with boxminus against the
// propagated centre point). Scaled unscented transform (van der Merwe); an optional, exact
// linear-substructure hook that propagates only the sigma points of the nonlinear coordinates;
// selection measurements use the EKF's sequential scalar update (exact for a linear function).
// docs/estimation.md §3.3–3.4 derives both. Compile-time dimensions, fixed-size storage, no
// virtual calls; the model concept is in gust/estimation/filter_model.hpp, the bookkeeping
// shared with Ekf<Model> in gust/estimation/detail/filter_core.hpp.
#pragma once

#include <array>
#include <cmath>
#include <string_view>

#include <Eigen/Core>

#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/estimation/detail/filter_core.hpp"
#include "gust/estimation/detail/kalman_update.hpp"
#include "gust/estimation/filter_model.hpp"

namespace gust {

template <typename Scalar, int N>
struct UkfConfig : FilterConfig<Scalar, N> {
  Scalar alpha = Scalar(1);  ///< sigma-point spread, in (0, 1]
  Scalar beta = Scalar(2);   ///< prior-distribution parameter (2 is optimal for a Gaussian), ≥ 0
  Scalar kappa = Scalar(0);  ///< secondary scaling; N + κ must be > 0

  Validation validate(std::string_view prefix = "ukf") const {
    Validation v = FilterConfig<Scalar, N>::validate(prefix);
    v.in_range("alpha", static_cast<double>(alpha), 1e-4, 1.0);
    v.require(alpha > Scalar(0), "alpha", "must be > 0");
    v.non_negative("beta", static_cast<double>(beta));
    v.finite("kappa", static_cast<double>(kappa));
    v.require(static_cast<double>(N) + static_cast<double>(kappa) > 0.0, "kappa",
              "must satisfy N + kappa > 0");
    return v;
  }
};

/// Precomputed weights of the scaled unscented transform for dimension n.
template <typename Scalar>
struct SigmaWeights {
  Scalar lambda = Scalar(0);
  Scalar gamma = Scalar(0);   ///< √(n + λ): sigma points at ±γ L_j
  Scalar mean0 = Scalar(0);   ///< w_m0
  Scalar cov0 = Scalar(0);    ///< w_c0
  Scalar other = Scalar(0);   ///< w_j, j ≠ 0 (mean and covariance)

  static SigmaWeights compute(int n, Scalar alpha, Scalar beta, Scalar kappa) {
    SigmaWeights w;
    const Scalar ns = static_cast<Scalar>(n);
    w.lambda = alpha * alpha * (ns + kappa) - ns;
    w.gamma = std::sqrt(ns + w.lambda);
    w.mean0 = w.lambda / (ns + w.lambda);
    w.cov0 = w.mean0 + Scalar(1) - alpha * alpha + beta;
    w.other = Scalar(1) / (Scalar(2) * (ns + w.lambda));
    return w;
  }
};

/// Model with its linear-substructure hook switched off, so that Ukf<FullUnscentedTransform<M>>
/// runs the full 2N + 1-point transform of M (to cross-check the exact shortcut, or to time it).
template <class M>
struct FullUnscentedTransform : M {
  static constexpr bool kUseLinearSubstructure = false;
  FullUnscentedTransform() = default;
  explicit FullUnscentedTransform(const M& m) : M(m) {}
  template <class... A>
  static FullUnscentedTransform from_config(const A&... a) {
    return FullUnscentedTransform(M::from_config(a...));
  }
};

template <class Model>
class Ukf : public detail::FilterCore<Ukf<Model>, Model,
                                      UkfConfig<typename ModelTraits<Model>::Scalar, ModelTraits<Model>::kTangentDim>> {
  using Base = detail::FilterCore<Ukf<Model>, Model,
                                  UkfConfig<typename ModelTraits<Model>::Scalar, ModelTraits<Model>::kTangentDim>>;
  friend Base;

 public:
  using typename Base::Config;
  using typename Base::Covariance;
  using typename Base::Input;
  using typename Base::ModelType;
  using typename Base::Scalar;
  using typename Base::State;
  using typename Base::Tangent;
  using typename Base::Traits;
  using Base::kInputDim;
  using Base::kStateDim;
  using Base::kTangentDim;
  static constexpr int kSigmaPoints = 2 * kTangentDim + 1;

 private:
  static constexpr int N = kTangentDim;
  static constexpr int kNl = Traits::kNonlinearDim > 0 ? Traits::kNonlinearDim : 0;
  static constexpr int kLin = N - kNl;

  template <class T, class = void>
  struct has_linear_hook : std::false_type {};
  template <class T>
  struct has_linear_hook<T, std::void_t<decltype(std::declval<const T&>().propagate_linear_covariance(
                                std::declval<const Mat<Scalar, kLin, kLin>&>(), std::declval<const Input&>(),
                                std::declval<Scalar>(), std::declval<Covariance&>()))>> : std::true_type {};

  // Tangent coordinates in Cholesky order: the declared nonlinear ones first, then the rest
  // in increasing order (the order the linear hook receives its C in).
  static constexpr std::array<int, N> make_order() {
    std::array<int, N> order{};
    bool nonlinear[N] = {};
    int k = 0;
    if constexpr (kNl > 0) {
      for (int i = 0; i < kNl; ++i) {
        order[k++] = Model::kNonlinearIndices[i];
        nonlinear[Model::kNonlinearIndices[i]] = true;
      }
    }
    for (int i = 0; i < N; ++i)
      if (!nonlinear[i]) order[k++] = i;
    return order;
  }
  static constexpr bool order_valid() {
    if constexpr (kNl > 0) {
      bool seen[N] = {};
      for (int i = 0; i < kNl; ++i) {
        const int j = Model::kNonlinearIndices[i];
        if (j < 0 || j >= N || seen[j]) return false;
        seen[j] = true;
      }
    }
    return true;
  }
  template <class T, class = void>
  struct hook_enabled : std::true_type {};
  template <class T>
  struct hook_enabled<T, std::void_t<decltype(T::kUseLinearSubstructure)>>
      : std::integral_constant<bool, T::kUseLinearSubstructure> {};

  static_assert(order_valid(),
                "Model::kNonlinearIndices must hold distinct tangent indices in [0, kTangentDim)");
  static constexpr std::array<int, N> kOrder = make_order();

 public:
  /// The model provides the exact linear-substructure shortcut (see the file comment).
  static constexpr bool kHasLinearSubstructure =
      kNl > 0 && kLin > 0 && has_linear_hook<Model>::value && hook_enabled<Model>::value;

  explicit Ukf(const Model& model = Model(), const Config& config = Config())
      : Base(model, config),
        w_(SigmaWeights<Scalar>::compute(N, this->config_.alpha, this->config_.beta, this->config_.kappa)) {}

  Status predict(const Input& u, Scalar dt) noexcept {
    const Status ok = this->check_prediction(u, dt);
    if (ok != Status::kOk) return ok;
    make_full();
    State x_new;
    Status st;
    if constexpr (kHasLinearSubstructure) {
      st = propagate_reduced(u, dt, x_new);
    } else {
      st = propagate_full(u, dt, x_new);
    }
    if (st != Status::kOk) return st;
    // P_[1 − cur_] holds the propagated covariance, lower triangle only (see propagate_*).
    return this->finish_prediction(x_new, u, dt);
  }

  const SigmaWeights<Scalar>& weights() const noexcept { return w_; }

 private:
  using Base::add_process_noise;
  using Base::config_;
  using Base::cur_;
  using Base::initialized_;
  using Base::last_;
  using Base::lower_only_;
  using Base::make_full;
  using Base::model_;
  using Base::P_;
  using Base::x_;

  // Lower Cholesky factor of P in kOrder; on failure the current covariance is repaired.
  bool ordered_factor(Covariance& L) noexcept {
    const Covariance& P = P_[cur_];
    for (int b = 0; b < N; ++b)
      for (int a = 0; a < N; ++a) L(a, b) = P(kOrder[a], kOrder[b]);
    if (cholesky_in_place(L)) return true;
    repair_covariance(P_[cur_], config_.variance_floor, config_.variance_cap);
    return false;
  }

  // Full scaled unscented transform through the transition (2N + 1 points).
  Status propagate_full(const Input& u, Scalar dt, State& x_new) noexcept {
    Covariance L;
    if (!ordered_factor(L)) return Status::kNotPositiveDefinite;
    const State Y0 = model_.transition(x_, u, dt);
    if (!gust::all_finite(Y0)) return Status::kNanDetected;
    for (int j = 0; j < N; ++j) {
      Tangent delta = Tangent::Zero();
      for (int a = j; a < N; ++a) delta(kOrder[a]) = w_.gamma * L(a, j);
      D_.col(2 * j) = Traits::minus(model_, model_.transition(Traits::plus(model_, x_, delta), u, dt), Y0);
      D_.col(2 * j + 1) =
          Traits::minus(model_, model_.transition(Traits::plus(model_, x_, Tangent(-delta)), u, dt), Y0);
    }
    const Tangent dbar = w_.other * D_.rowwise().sum();
    x_new = Traits::plus(model_, Y0, dbar);
    if (!gust::all_finite(x_new)) return Status::kNanDetected;
    D_.colwise() -= dbar;
    Covariance& Pn = P_[1 - cur_];
    Pn.setZero();
    lower_rank_update(Pn, D_, 2 * N, w_.other);
    lower_rank_update(Pn, dbar, 1, w_.cov0);  // (a Tangent is the N × 1 matrix: no copy)
    return Status::kOk;
  }

  // The same transform through the 2n + 1 points that move the nonlinear coordinates, plus
  // the closed-form contribution of the linear ones (see the file comment).
  Status propagate_reduced(const Input& u, Scalar dt, State& x_new) noexcept {
    if constexpr (kHasLinearSubstructure) {
      const Covariance& P = P_[cur_];
      Mat<Scalar, kNl, kNl> L;
      Mat<Scalar, kNl, kLin> Mt;  // L⁻¹ P_nl, so that M = Mtᵀ = P_ln L⁻ᵀ
      Mat<Scalar, kLin, kLin> C;
      for (int b = 0; b < kNl; ++b)
        for (int a = 0; a < kNl; ++a) L(a, b) = P(kOrder[a], kOrder[b]);
      if (!cholesky_in_place(L)) {
        repair_covariance(P_[cur_], config_.variance_floor, config_.variance_cap);
        return Status::kNotPositiveDefinite;
      }
      for (int c = 0; c < kLin; ++c) {
        const int lc = kOrder[kNl + c];
        for (int i = 0; i < kNl; ++i) {
          Scalar s = P(kOrder[i], lc);
          for (int k = 0; k < i; ++k) s -= L(i, k) * Mt(k, c);
          Mt(i, c) = s / L(i, i);
        }
      }
      for (int b = 0; b < kLin; ++b)
        for (int a = 0; a < kLin; ++a) C(a, b) = P(kOrder[kNl + a], kOrder[kNl + b]);
      // C = P_ll − M Mᵀ with M = Mtᵀ (lower triangle, mirrored: the hook may read all of C).
      const Mat<Scalar, kLin, kNl> M = Mt.transpose();
      lower_rank_update(C, M, kNl, Scalar(-1));
      mirror_lower(C);
      const State Y0 = model_.transition(x_, u, dt);
      if (!gust::all_finite(Y0)) return Status::kNanDetected;
      // Every entry of delta is written: the j leading nonlinear coordinates are zero (L is
      // lower triangular), so no full zeroing per sigma point (a memset call on ARM).
      Tangent delta;
      for (int j = 0; j < kNl; ++j) {
        for (int a = 0; a < j; ++a) delta(kOrder[a]) = Scalar(0);
        for (int a = j; a < kNl; ++a) delta(kOrder[a]) = w_.gamma * L(a, j);
        for (int c = 0; c < kLin; ++c) delta(kOrder[kNl + c]) = w_.gamma * Mt(j, c);
        Dn_.col(2 * j) = Traits::minus(model_, model_.transition(Traits::plus(model_, x_, delta), u, dt), Y0);
        Dn_.col(2 * j + 1) =
            Traits::minus(model_, model_.transition(Traits::plus(model_, x_, Tangent(-delta)), u, dt), Y0);
      }
      const Tangent dbar = w_.other * Dn_.rowwise().sum();
      x_new = Traits::plus(model_, Y0, dbar);
      if (!gust::all_finite(x_new)) return Status::kNanDetected;
      Dn_.colwise() -= dbar;
      Covariance& Pn = P_[1 - cur_];
      model_.propagate_linear_covariance(C, u, dt, Pn);
      lower_rank_update(Pn, Dn_, 2 * kNl, w_.other);
      const Scalar wd = w_.cov0 + Scalar(2 * kLin) * w_.other;
      lower_rank_update(Pn, dbar, 1, wd);
      return Status::kOk;
    } else {
      (void)u;
      (void)dt;
      (void)x_new;
      return Status::kInvalidArgument;
    }
  }

  // Unscented measurement update with innovations ν_i = z ⊟ h(χ_i); h_i − h̄ = −(ν_i − ν̄).
  template <class Z>
  Status full_update(const Z& meas, const typename MeasurementTraits<Z, Model>::Measurement& z,
                     const typename MeasurementTraits<Z, Model>::Innovation& nu0, MeasurementMask mask) noexcept {
    using MT = MeasurementTraits<Z, Model>;
    constexpr int M = MT::kDim;
    make_full();
    Covariance L;
    if (!ordered_factor(L)) return Status::kNotPositiveDefinite;
    Mat<Scalar, M, 2 * N> Nu;
    for (int j = 0; j < N; ++j) {
      Tangent delta = Tangent::Zero();
      for (int a = j; a < N; ++a) delta(kOrder[a]) = w_.gamma * L(a, j);
      D_.col(2 * j) = delta;
      D_.col(2 * j + 1) = -delta;
      Nu.col(2 * j) = meas.innovation(Traits::plus(model_, x_, delta), z);
      Nu.col(2 * j + 1) = meas.innovation(Traits::plus(model_, x_, Tangent(-delta)), z);
    }
    for (int i = 0; i < M; ++i)
      if (!mask_has(mask, i)) Nu.row(i).setZero();
    typename MT::Innovation n0 = nu0;
    for (int i = 0; i < M; ++i)
      if (!mask_has(mask, i)) n0(i) = Scalar(0);
    if (!gust::all_finite(Nu)) return Status::kNanInput;
    const typename MT::Innovation nubar = w_.mean0 * n0 + w_.other * Nu.rowwise().sum();
    Nu.colwise() -= nubar;
    const typename MT::Innovation c0 = n0 - nubar;
    typename MT::NoiseCovariance R = MT::noise_covariance(meas);
    if (!gust::all_finite(R)) return Status::kInvalidArgument;
    Mat<Scalar, M, M> S;
    S.noalias() = w_.other * (Nu * Nu.transpose());
    S.noalias() += w_.cov0 * (c0 * c0.transpose());
    S += R;
    Mat<Scalar, M, M> LS;
    const Status test = this->innovation_test(S, nubar, mask, MT::gate(meas), LS);
    if (test != Status::kOk) return test;
    Mat<Scalar, N, M> Pxz;
    Pxz.noalias() = -w_.other * (D_ * Nu.transpose());
    Mat<Scalar, N, M> K;
    Base::gain(LS, Pxz, K);
    const Tangent dx = K * nubar;
    Covariance& Pn = P_[1 - cur_];
    Pn = P_[cur_];
    Pn.noalias() -= K * Pxz.transpose();
    return this->finish_update(dx);
  }

  SigmaWeights<Scalar> w_;
  // Scratch, zeroed once so that copying or moving a filter never reads indeterminate values.
  Mat<Scalar, N, 2 * N> D_ = Mat<Scalar, N, 2 * N>::Zero();  // sigma-point deviations (full transform)
  Mat<Scalar, N, 2 * (kNl > 0 ? kNl : 1)> Dn_ = Mat<Scalar, N, 2 * (kNl > 0 ? kNl : 1)>::Zero();  // reduced transform
};

}  // namespace gust
