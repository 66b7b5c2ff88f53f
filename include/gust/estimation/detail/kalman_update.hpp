// Implementation details shared by gust::Ekf and gust::Ukf (not a public API): a fixed-size
// Cholesky check, the sequential scalar update for selection measurements, the dense
// Joseph-form update, masking, and the covariance repair. Everything is fixed-size,
// allocation-free and exception-free.
#pragma once

#include <array>
#include <cmath>

#include <Eigen/Core>

#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/estimation/filter_model.hpp"

namespace gust {
namespace detail {

/// In-place lower Cholesky factor of a symmetric N×N matrix (reads the lower triangle).
/// Returns false when a pivot is not strictly positive and finite. A plain fixed-size loop:
/// cheaper than Eigen's dynamic-block LLT at these sizes and obviously allocation-free.
template <int J, typename Scalar, int N>
bool cholesky_from_column(Mat<Scalar, N, N>& A, Scalar rel_tol) noexcept {
  if constexpr (J == N) {
    return true;
  } else {
    // Left-looking column J: fixed-size segments down contiguous columns, so the compiler
    // vectorises and unrolls every update; no reduction, so no reassociation is needed.
    constexpr int R = N - J;
    const Scalar a = A(J, J);
    auto col = A.template block<R, 1>(J, J);
    for (int k = 0; k < J; ++k) col.noalias() -= A(J, k) * A.template block<R, 1>(J, k);
    const Scalar d = A(J, J);
    if (!(d > rel_tol * a) || !(d > Scalar(0)) || !(d < std::numeric_limits<Scalar>::infinity())) return false;
    const Scalar l = std::sqrt(d);
    col *= Scalar(1) / l;
    A(J, J) = l;
    return cholesky_from_column<J + 1>(A, rel_tol);
  }
}

/// In-place lower Cholesky factor of a symmetric N×N matrix (reads the lower triangle; the
/// strict upper triangle is left as it was). Returns false when a pivot is not strictly
/// positive and finite, or not above rel_tol times its diagonal entry (the conditional
/// variance of a coordinate given the earlier ones, relative to its variance). Unrolled at
/// compile time: cheaper than Eigen's dynamic-block LLT at these sizes, allocation-free.
template <typename Scalar, int N>
bool cholesky_in_place(Mat<Scalar, N, N>& A, Scalar rel_tol = Scalar(0)) noexcept {
  return cholesky_from_column<0>(A, rel_tol);
}

/// Relative pivot margin of the health check: a covariance whose conditional variances fall
/// to within rounding of zero (64 ε of the variance) is treated as not positive definite.
template <typename Scalar>
constexpr Scalar kPdRelativeTolerance = Scalar(64) * std::numeric_limits<Scalar>::epsilon();

/// True when P is finite and positive definite with a margin (reads the lower triangle).
template <typename Scalar, int N>
bool positive_definite(const Mat<Scalar, N, N>& P) noexcept {
  Mat<Scalar, N, N> L = P;
  return cholesky_in_place(L, kPdRelativeTolerance<Scalar>);
}

/// Solves L Lᵀ x = b in place for a factor from cholesky_in_place.
template <typename Scalar, int N>
void cholesky_solve_in_place(const Mat<Scalar, N, N>& L, Vec<Scalar, N>& b) noexcept {
  for (int i = 0; i < N; ++i) {
    Scalar s = b(i);
    for (int k = 0; k < i; ++k) s -= L(i, k) * b(k);
    b(i) = s / L(i, i);
  }
  for (int i = N - 1; i >= 0; --i) {
    Scalar s = b(i);
    for (int k = i + 1; k < N; ++k) s -= L(k, i) * b(k);
    b(i) = s / L(i, i);
  }
}

/// Repair of a covariance that lost definiteness: keep the (floored, finite) variances and drop
/// the correlations. Crude, but always PD, and it keeps the filter running with honest
/// (larger-than-needed) uncertainty instead of producing NaNs.
template <typename Scalar, int N>
void repair_covariance(Mat<Scalar, N, N>& P, const Vec<Scalar, N>& floor,
                       const Vec<Scalar, N>& cap) noexcept {
  for (int i = 0; i < N; ++i) {
    Scalar d = P(i, i);
    if (!(d >= floor(i))) d = floor(i) > Scalar(0) ? floor(i) : cap(i);  // NaN, negative, tiny
    if (!(d <= cap(i))) d = cap(i);
    if (!(d > Scalar(0))) d = std::numeric_limits<Scalar>::min();
    P.col(i).setZero();
    P(i, i) = d;
  }
}

/// Applies the lower bounds of the variances; NaN is raised too (caught later as non-PD).
template <typename Scalar, int N>
void apply_floor(Mat<Scalar, N, N>& P, const Vec<Scalar, N>& floor) noexcept {
  for (int i = 0; i < N; ++i)
    if (!(P(i, i) >= floor(i))) P(i, i) = floor(i);
}

/// Caps the variances, scaling row and column so correlations and definiteness are kept.
template <typename Scalar, int N>
void apply_cap(Mat<Scalar, N, N>& P, const Vec<Scalar, N>& cap) noexcept {
  for (int i = 0; i < N; ++i) {
    if (P(i, i) > cap(i)) {
      const Scalar s = std::sqrt(cap(i) / P(i, i));
      P.row(i) *= s;
      P.col(i) *= s;
      P(i, i) = cap(i);
    }
  }
}

/// (P + Pᵀ)/2 in place.
template <typename Scalar, int N>
void symmetrize_in_place(Mat<Scalar, N, N>& P) noexcept {
  for (int j = 0; j < N; ++j)
    for (int i = j + 1; i < N; ++i) {
      const Scalar m = (P(i, j) + P(j, i)) * Scalar(0.5);
      P(i, j) = m;
      P(j, i) = m;
    }
}

/// Lower triangle of P += alpha · U(:, 0:m) U(:, 0:m)ᵀ (the strict upper triangle is not
/// touched; see mirror_lower). Column B is a fixed-size segment, so every column is unrolled
/// and vectorised; half the work of the full product.
template <int B = 0, typename Scalar, int N, int K>
void lower_rank_update(Mat<Scalar, N, N>& P, const Mat<Scalar, N, K>& U, int m, Scalar alpha) noexcept {
  if constexpr (B < N) {
    constexpr int R = N - B;
    auto col = P.template block<R, 1>(B, B);
    if (m == K) {
      // One fixed-size (R × K)(K × 1) product: the K terms accumulate in registers.
      const Vec<Scalar, K> w = alpha * U.row(B).transpose();
      col.noalias() += U.template block<R, K>(B, 0).lazyProduct(w);
    } else {
      for (int k = 0; k < m; ++k) col.noalias() += (alpha * U(B, k)) * U.template block<R, 1>(B, k);
    }
    lower_rank_update<B + 1>(P, U, m, alpha);
  }
}

/// Copies the strict lower triangle onto the upper one: P exactly symmetric.
template <typename Scalar, int N>
void mirror_lower(Mat<Scalar, N, N>& P) noexcept {
  for (int j = 0; j < N; ++j)
    for (int i = j + 1; i < N; ++i) P(j, i) = P(i, j);
}

/// Column j of a symmetric matrix of which only the lower triangle is valid.
template <typename Scalar, int N>
Vec<Scalar, N> lower_column(const Mat<Scalar, N, N>& P, int j) noexcept {
  Vec<Scalar, N> c;
  for (int i = 0; i < j; ++i) c(i) = P(j, i);
  for (int i = j; i < N; ++i) c(i) = P(i, j);
  return c;
}

/// Entry (a, b) of a symmetric matrix of which only the lower triangle is valid.
template <typename Scalar, int N>
Scalar lower_entry(const Mat<Scalar, N, N>& P, int a, int b) noexcept {
  return a >= b ? P(a, b) : P(b, a);
}

/// Active components: masked in and with a finite innovation; non-finite active → kNanInput.
template <typename Scalar, int M>
Status check_innovation(const Vec<Scalar, M>& nu, MeasurementMask mask, int* dof) noexcept {
  int n = 0;
  for (int i = 0; i < M; ++i) {
    if (!mask_has(mask, i)) continue;
    if (!std::isfinite(nu(i))) return Status::kNanInput;
    ++n;
  }
  *dof = n;
  return Status::kOk;
}

/// NIS νᵀ S⁻¹ ν of a selection measurement over its active components, S = P[sel, sel] + diag(r)
/// (reads the lower triangle of P). Used before the update for gating (the sequential pass
/// gives it for free otherwise).
template <typename Scalar, int N, int M>
Status selection_nis(const Mat<Scalar, N, N>& P, const std::array<int, static_cast<std::size_t>(M)>& sel,
                     const Vec<Scalar, M>& r, const Vec<Scalar, M>& nu, MeasurementMask mask,
                     Scalar* nis) noexcept {
  Mat<Scalar, M, M> S;
  Vec<Scalar, M> b;
  for (int i = 0; i < M; ++i) {
    const bool ai = mask_has(mask, i);
    b(i) = ai ? nu(i) : Scalar(0);
    for (int j = 0; j < M; ++j) {
      const bool aj = mask_has(mask, j);
      S(i, j) = (ai && aj) ? lower_entry(P, sel[i], sel[j]) : Scalar(0);
    }
    S(i, i) = ai ? S(i, i) + r(i) : Scalar(1);
  }
  if (!cholesky_in_place(S)) return Status::kNotPositiveDefinite;
  Vec<Scalar, M> y = b;
  cholesky_solve_in_place(S, y);
  *nis = b.dot(y);
  return Status::kOk;
}

/// Sequential scalar updates for a selection measurement with diagonal R (in place).
/// For component k (state j = sel[k]) with the optimal gain g = P e_j / s, s = P_jj + r_k, the
/// Joseph form (I − g e_jᵀ) P (I − g e_jᵀ)ᵀ + g r_k gᵀ equals P − c cᵀ / s with c = P e_j, i.e.
/// P ← P − u uᵀ with u = c / √s. The components are processed one after the other on the
/// columns P e_j the later ones need (each c sees the earlier downdates), and the m downdates
/// are applied to P in one pass, P ← P − U Uᵀ: the arithmetic of m scalar updates in one sweep
/// over the lower triangle of P, which is all this function reads and writes (the filters
/// mirror it when a full matrix is needed, so P stays exactly symmetric). The
/// innovation of a later component sees the earlier corrections, ν_k ← ν_k − dx_j (exact for a
/// selection), and Σ ν_k² / s_k is the batch NIS. Returns kNotPositiveDefinite on a bad pivot
/// (P unchanged then).
template <typename Scalar, int N, int M>
Status sequential_selection_update(Mat<Scalar, N, N>& P, Vec<Scalar, N>& dx,
                                   const std::array<int, static_cast<std::size_t>(M)>& sel,
                                   const Vec<Scalar, M>& r, const Vec<Scalar, M>& nu,
                                   MeasurementMask mask, Scalar* nis) noexcept {
  Mat<Scalar, N, M> U;  // columns: P e_j, downdated by the earlier components, then scaled to u
  int act[M];
  int m = 0;
  for (int i = 0; i < M; ++i)
    if (mask_has(mask, i)) act[m++] = i;
  for (int k = 0; k < m; ++k) U.col(k) = lower_column(P, sel[act[k]]);
  Scalar acc = Scalar(0);
  for (int k = 0; k < m; ++k) {
    const int i = act[k];
    const int j = sel[i];
    const Scalar s = U(j, k) + r(i);
    if (!(s > Scalar(0)) || !std::isfinite(s)) return Status::kNotPositiveDefinite;
    const Scalar inv_s = Scalar(1) / s;
    const Scalar innov = nu(i) - dx(j);
    acc += innov * innov * inv_s;
    dx.noalias() += (innov * inv_s) * U.col(k);
    U.col(k) *= std::sqrt(inv_s);
    for (int l = k + 1; l < m; ++l) U.col(l).noalias() -= U(sel[act[l]], k) * U.col(k);
  }
  lower_rank_update(P, U, m, Scalar(-1));
  *nis = acc;
  return Status::kOk;
}

/// Variances after an update must be positive and finite (cheap O(N) invariant).
template <typename Scalar, int N>
bool diagonal_healthy(const Mat<Scalar, N, N>& P) noexcept {
  for (int i = 0; i < N; ++i)
    if (!(P(i, i) > Scalar(0)) || !std::isfinite(P(i, i))) return false;
  return true;
}

/// Mask with the low M bits of `mask` (components beyond the measurement's size dropped).
template <int M>
constexpr MeasurementMask clip_mask(MeasurementMask mask) noexcept {
  return M >= 32 ? mask : (mask & ((MeasurementMask{1} << M) - 1u));
}

/// Measurement noise variances of the active components must be positive and finite.
template <typename Scalar, int M>
bool noise_valid(const Vec<Scalar, M>& r, MeasurementMask mask) noexcept {
  for (int i = 0; i < M; ++i)
    if (mask_has(mask, i) && (!(r(i) > Scalar(0)) || !std::isfinite(r(i)))) return false;
  return true;
}

/// The selection-measurement update shared by Ekf and Ukf: optional χ² gate on the batch NIS,
/// then sequential scalar updates, variance floors, health check, x ← x ⊞ dx. Reads and writes
/// only the lower triangle of P. On a failed pivot or health check the covariance is repaired,
/// the state is left as it was, and kNotPositiveDefinite is returned. `nu` has been checked
/// finite on the active components.
template <class Model, class Z>
Status selection_update(const Model& model,
                        const FilterConfig<typename ModelTraits<Model>::Scalar,
                                           ModelTraits<Model>::kTangentDim>& cfg,
                        typename ModelTraits<Model>::State& x,
                        typename ModelTraits<Model>::Covariance& P, const Z& meas,
                        const typename MeasurementTraits<Z, Model>::Innovation& nu,
                        MeasurementMask mask, UpdateInfo<typename ModelTraits<Model>::Scalar>& info) noexcept {
  using T = ModelTraits<Model>;
  using MT = MeasurementTraits<Z, Model>;
  using Scalar = typename T::Scalar;
  const Vec<Scalar, MT::kDim> r = meas.noise_variance();
  if (!noise_valid(r, mask)) return Status::kInvalidArgument;
  const Scalar gate = MT::gate(meas);
  if (gate_enabled(gate)) {
    Scalar nis = Scalar(0);
    if (selection_nis(P, Z::kSelection, r, nu, mask, &nis) != Status::kOk) {
      repair_covariance(P, cfg.variance_floor, cfg.variance_cap);
      return Status::kNotPositiveDefinite;
    }
    info.nis = nis;
    if (!(nis <= gate)) {
      info.gated = true;
      return Status::kGated;
    }
  }
  typename T::Tangent dx = T::Tangent::Zero();
  Scalar nis = Scalar(0);
  Status st = sequential_selection_update(P, dx, Z::kSelection, r, nu, mask, &nis);
  if (!gate_enabled(gate)) info.nis = nis;
  apply_floor(P, cfg.variance_floor);
  if (st != Status::kOk || !dx.allFinite() || !diagonal_healthy(P) ||
      (checks_after_update(cfg.pd_check) && !positive_definite(P))) {
    repair_covariance(P, cfg.variance_floor, cfg.variance_cap);
    return Status::kNotPositiveDefinite;
  }
  x = T::plus(model, x, dx);
  return T::finish(model, x, P);
}

/// Re-initialises the selected states from a selection measurement: x[sel] ← z, their
/// correlations dropped and their variances set to R (a PD-preserving reset, PX4-EKF2 style,
/// for a filter that has been rejecting a measurement for too long).
template <class Model, class Z>
Status selection_reset(const Model& model,
                       typename ModelTraits<Model>::State& x,
                       typename ModelTraits<Model>::Covariance& P, const Z& meas,
                       const typename MeasurementTraits<Z, Model>::Innovation& nu,
                       MeasurementMask mask) noexcept {
  using T = ModelTraits<Model>;
  using MT = MeasurementTraits<Z, Model>;
  using Scalar = typename T::Scalar;
  const Vec<Scalar, MT::kDim> r = meas.noise_variance();
  if (!noise_valid(r, mask)) return Status::kInvalidArgument;
  typename T::Tangent dx = T::Tangent::Zero();
  for (int i = 0; i < MT::kDim; ++i)
    if (mask_has(mask, i)) dx(Z::kSelection[i]) = nu(i);
  x = T::plus(model, x, dx);
  for (int i = 0; i < MT::kDim; ++i) {
    if (!mask_has(mask, i)) continue;
    const int j = Z::kSelection[i];
    P.row(j).setZero();
    P.col(j).setZero();
    P(j, j) = r(i);
  }
  return T::finish(model, x, P);
}

/// x ← x ⊞ δ with δ non-zero only at the tangent coordinates idx, whose correlations are
/// dropped and whose variances are set (a PD-preserving reset of part of the state).
template <class Model, std::size_t KS>
Status reset_coordinates(const Model& model, typename ModelTraits<Model>::State& x,
                         typename ModelTraits<Model>::Covariance& P, const std::array<int, KS>& idx,
                         const Vec<typename ModelTraits<Model>::Scalar, static_cast<int>(KS)>& delta,
                         const Vec<typename ModelTraits<Model>::Scalar, static_cast<int>(KS)>& variance) noexcept {
  constexpr int K = static_cast<int>(KS);
  using T = ModelTraits<Model>;
  using Scalar = typename T::Scalar;
  if (!delta.allFinite()) return Status::kNanInput;
  for (int i = 0; i < K; ++i) {
    if (idx[static_cast<std::size_t>(i)] < 0 || idx[static_cast<std::size_t>(i)] >= T::kTangentDim ||
        !(variance(i) > Scalar(0)) || !std::isfinite(variance(i)))
      return Status::kInvalidArgument;
  }
  typename T::Tangent dx = T::Tangent::Zero();
  for (int i = 0; i < K; ++i) dx(idx[static_cast<std::size_t>(i)]) = delta(i);
  x = T::plus(model, x, dx);
  for (int i = 0; i < K; ++i) {
    const int j = idx[static_cast<std::size_t>(i)];
    P.row(j).setZero();
    P.col(j).setZero();
    P(j, j) = variance(i);
  }
  return T::finish(model, x, P);
}

}  // namespace detail
}  // namespace gust
