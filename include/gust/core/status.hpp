// Status codes returned by every hot-path call in gust (filter steps, controller steps,
// solver iterations). Hot paths never throw: they report what happened through these codes,
// which are reset on every call, and `worst()` keeps the more severe of two.
#pragma once

#include <cstdint>

namespace gust {

/// Declared from benign to severe: the enum order is the severity order.
enum class Status : std::uint8_t {
  kOk = 0,               ///< Everything nominal.
  kSaturated,            ///< Output clipped to its limits (a warning, the output is valid).
  kGated,                ///< A measurement rejected by the Mahalanobis outlier gate (by design).
  kMaxIter,              ///< Iteration limit reached before the tolerance (the iterate is usable).
  kMinStep,              ///< Line search step became too small (the iterate is usable).
  kFallback,             ///< A fallback output (shifted previous solution, safe hover) was used.
  kInvalidDt,            ///< dt non-positive, non-finite or above the configured maximum; rejected.
  kNanInput,             ///< A NaN or Inf in an input; the input was rejected.
  kInvalidArgument,      ///< An input outside its domain (e.g. a non-unit quaternion); rejected.
  kNotInitialized,       ///< Called before initialisation.
  kInfeasible,           ///< The problem (or a QP) is infeasible.
  kQpFailure,            ///< The QP sub-solver failed.
  kNotPositiveDefinite,  ///< A covariance or KKT matrix lost positive definiteness (repaired).
  kNanDetected,          ///< A NaN/Inf was produced internally; state rolled back.
  kInvalidConfig,        ///< The object was built from an invalid configuration: nothing runs.
};

/// A short, stable, human-readable name for a status (for logs and test messages).
constexpr const char* to_string(Status s) noexcept {
  switch (s) {
    case Status::kOk: return "ok";
    case Status::kSaturated: return "saturated";
    case Status::kGated: return "gated";
    case Status::kMaxIter: return "max_iter";
    case Status::kMinStep: return "min_step";
    case Status::kFallback: return "fallback";
    case Status::kInvalidDt: return "invalid_dt";
    case Status::kNanInput: return "nan_input";
    case Status::kInvalidArgument: return "invalid_argument";
    case Status::kNotInitialized: return "not_initialized";
    case Status::kInfeasible: return "infeasible";
    case Status::kQpFailure: return "qp_failure";
    case Status::kNotPositiveDefinite: return "not_positive_definite";
    case Status::kNanDetected: return "nan_detected";
    case Status::kInvalidConfig: return "invalid_config";
  }
  return "unknown";
}

/// Severity rank, 0 for kOk: benign warnings (saturated, gated, iteration limits), then
/// fallbacks, rejected inputs, solver failures, internal numerical failures, bad configuration.
constexpr int severity(Status s) noexcept { return static_cast<int>(s); }

/// True when the result of the call may be used as is (kOk or a mere saturation warning).
constexpr bool is_ok(Status s) noexcept { return s == Status::kOk || s == Status::kSaturated; }

/// Keeps the more severe of two statuses (a later error never hides an earlier one).
constexpr Status worst(Status a, Status b) noexcept { return severity(a) >= severity(b) ? a : b; }

}  // namespace gust
