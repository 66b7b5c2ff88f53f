// Path-following guidance (paper §IV-B): a spatially parameterised path through waypoints, the
// vehicle's progress along it as the closest path point, and a reference velocity along the path
// tangent at a commanded speed. Because the reference is the closest point rather than a point
// moving in time, a large disturbance does not build up an error that the controller would later
// fly aggressively to recover (the paper's reason for path following). Progress is monotone and
// searched in a window ahead, so a path that comes back near itself does not make it jump.
// The geometry (lines and tangent arcs, exact arc length) is in detail/guidance_geometry.hpp,
// the speed profile v_ref(s) in detail/guidance_profile.hpp; docs/control.md ("Guidance")
// derives both. Fixed capacity (template parameter), no allocation anywhere.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>

#include <Eigen/Core>

#include "gust/control/controller.hpp"
#include "gust/core/assert.hpp"
#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/geometry/so3.hpp"

namespace gust {

/// What the guidance is doing.
enum class GuidancePhase : std::uint8_t {
  kNoPath = 0,  ///< no path set; reference_at() returns NaN, which every controller rejects
  kFollowing,   ///< along the path (cruise, corner slow-downs)
  kArriving,    ///< on the final slow-down towards the last waypoint
  kHolding,     ///< latched at the final point (v_ref = 0): position hold
};

constexpr const char* to_string(GuidancePhase p) noexcept {
  switch (p) {
    case GuidancePhase::kNoPath: return "no_path";
    case GuidancePhase::kFollowing: return "following";
    case GuidancePhase::kArriving: return "arriving";
    case GuidancePhase::kHolding: return "holding";
  }
  return "unknown";
}

/// A point of the path geometry at arc length s.
template <typename Scalar = double>
struct PathPoint {
  Vec3<Scalar> p_W = Vec3<Scalar>::Zero();              ///< position
  Vec3<Scalar> tangent_W = Vec3<Scalar>::UnitX();       ///< unit tangent (direction of travel)
  Vec3<Scalar> curvature_W = Vec3<Scalar>::Zero();      ///< κ n: towards the centre, |·| = 1/r
};

/// I − t tᵀ for the reference tangent t: maps a position error to its cross-track part. Constant
/// per reference, so it is also the Jacobian of cross_track_error() with respect to p — what a
/// soft cross-track constraint ‖(I − t tᵀ)(p_k − p_ref,k)‖ ≤ e_max + ε (paper §IV-D) linearises to.
template <typename Scalar>
Mat3<Scalar> cross_track_projector(const PositionReference<Scalar>& ref) noexcept {
  return Mat3<Scalar>::Identity() - ref.tangent_W * ref.tangent_W.transpose();
}

/// (I − t tᵀ)(p − p_ref): the deviation of p from the reference, perpendicular to the tangent.
template <typename Scalar>
Vec3<Scalar> cross_track_error(const Vec3<Scalar>& p_W, const PositionReference<Scalar>& ref) noexcept {
  const Vec3<Scalar> e = p_W - ref.p_W;
  return e - ref.tangent_W.dot(e) * ref.tangent_W;
}

template <typename Scalar = double, int MaxWaypoints = 32>
class PathGuidance final : public ReferenceSource<Scalar> {
  static_assert(MaxWaypoints >= 1, "a path needs at least one waypoint");

 public:
  static constexpr int kMaxWaypoints = MaxWaypoints;
  /// n waypoints → n−1 lines and at most n−2 corner arcs.
  static constexpr int kMaxPrimitives = MaxWaypoints > 1 ? 2 * MaxWaypoints - 3 : 1;
  /// ≤ 3 speed pieces per primitive (ramp up, cruise, ramp down) + the arrival tail.
  static constexpr int kMaxPieces = 3 * kMaxPrimitives + 1;

  struct Config {
    Scalar speed = Scalar(0.5);                    ///< commanded speed v_cmd [m/s]
    Scalar max_acceleration = Scalar(1.0);         ///< a_max of the along-path ramps [m/s²]
    Scalar max_lateral_acceleration = Scalar(2.0); ///< v² / r limit on corner arcs [m/s²]
    Scalar corner_radius = Scalar(0);              ///< 0: polyline; > 0: round corners [m]
    Scalar max_corner_speed_jump = Scalar(0.2);    ///< |Δv_ref| allowed at a sharp corner [m/s]
    Scalar min_speed = Scalar(0.05);               ///< floor of corner/arc speeds (never stall) [m/s]
    Scalar arrival_gain = Scalar(1.5);             ///< k_arr of the tail v = k_arr d [1/s] (best near the PID's k_p/k_d)
    Scalar arrival_distance = Scalar(0.01);        ///< latch into holding below this d [m]
    Scalar search_window = Scalar(1.0);            ///< progress search window ahead of s [m]
    Scalar yaw = Scalar(0);                        ///< yaw reference [rad]

    Validation validate() const {
      Validation v("guidance");
      // Upper bounds far beyond any multirotor, so that a typo (1e30) is caught, not flown.
      v.in_range("speed", static_cast<double>(speed), 1e-6, 1e3);
      v.in_range("max_acceleration", static_cast<double>(max_acceleration), 1e-6, 1e3);
      v.in_range("max_lateral_acceleration", static_cast<double>(max_lateral_acceleration), 1e-6, 1e3);
      v.in_range("corner_radius", static_cast<double>(corner_radius), 0.0, 1e6);
      v.in_range("max_corner_speed_jump", static_cast<double>(max_corner_speed_jump), 1e-6, 1e3);
      v.in_range("min_speed", static_cast<double>(min_speed), 1e-6, 1e3);
      v.require(!(min_speed > speed), "min_speed", "must be <= speed");
      v.in_range("arrival_gain", static_cast<double>(arrival_gain), 1e-6, 1e3);
      v.in_range("arrival_distance", static_cast<double>(arrival_distance), 0.0, 1e6);
      v.in_range("search_window", static_cast<double>(search_window), 1e-6, 1e6);
      v.finite("yaw", static_cast<double>(yaw));
      return v;
    }
  };

  PathGuidance() : PathGuidance(Config{}) {}
  /// Never throws: with an invalid config, configured() is false, set_path() and update()
  /// return kInvalidConfig and no path is ever set (reference_at() stays NaN, which every
  /// controller rejects); validation() names the bad field.
  explicit PathGuidance(const Config& config) : cfg_(config), configured_(config.validate().ok()) {}

  bool configured() const noexcept { return configured_; }
  Validation validation() const { return cfg_.validate(); }

  const Config& config() const noexcept { return cfg_; }

  /// Sets a new path (1 … MaxWaypoints points; one point = hover there) and resets progress to
  /// its start. A point closer to the previous kept one than merge_distance(previous) is dropped
  /// (merged into it: such a segment has no usable direction), so points that all merge are a
  /// hover at the first. Returns kInvalidArgument (bad count, or a path whose segment or total
  /// length overflows) or kNanInput (non-finite point) and leaves the previous path untouched
  /// on failure.
  Status set_path(const Vec3<Scalar>* waypoints, int count) noexcept {
    if (!configured_) return Status::kInvalidConfig;
    if (waypoints == nullptr || count < 1 || count > MaxWaypoints) return Status::kInvalidArgument;
    for (int i = 0; i < count; ++i)
      if (!all_finite(waypoints[i])) return Status::kNanInput;
    Scalar total(0);  // squared lengths overflow before the lengths do: reject either
    for (int i = 0; i + 1 < count; ++i) {
      const Scalar d2 = (waypoints[i + 1] - waypoints[i]).squaredNorm();
      total += std::sqrt(d2);
      if (!is_finite(d2) || !is_finite(total)) return Status::kInvalidArgument;
    }
    build_geometry(waypoints, count);
    build_profile();
    reset();
    return Status::kOk;
  }
  Status set_path(std::initializer_list<Vec3<Scalar>> waypoints) noexcept {
    return set_path(waypoints.begin(), static_cast<int>(waypoints.size()));
  }

  /// Changes the commanded speed (rebuilds the speed profile, keeps the progress).
  Status set_speed(Scalar speed) noexcept {
    if (!is_finite(speed)) return Status::kNanInput;
    if (!(speed >= cfg_.min_speed)) return Status::kInvalidArgument;
    cfg_.speed = speed;
    if (has_path()) build_profile();
    update_phase();
    return Status::kOk;
  }

  Status set_yaw(Scalar yaw) noexcept {
    if (!is_finite(yaw)) return Status::kNanInput;
    cfg_.yaw = yaw;
    return Status::kOk;
  }

  /// Restarts at arc length `progress` (clamped to the path), e.g. after a re-plan.
  void reset(Scalar progress = Scalar(0)) noexcept {
    s_ = is_finite(progress) ? clamp(progress, Scalar(0), length_) : Scalar(0);
    holding_ = has_path() && (n_prim_ == 0 || length_ - s_ <= cfg_.arrival_distance);
    if (holding_) s_ = length_;
    e_along_ = Scalar(0);
    e_cross_.setZero();
    update_phase();
  }

  /// Projects the vehicle position onto [s, s + search_window] of the path and advances the
  /// progress to the closest point (earliest one on ties). Returns kNotInitialized without a
  /// path, kNanInput for a non-finite position, kInvalidArgument for one so far away that its
  /// errors overflow (progress and errors unchanged in both cases).
  Status update(const Vec3<Scalar>& p_W) noexcept {
    if (!configured_) return Status::kInvalidConfig;
    if (!has_path()) return Status::kNotInitialized;
    if (!all_finite(p_W)) return Status::kNanInput;
    Scalar s = s_;
    bool holding = holding_;
    if (!holding) {
      s = project(p_W, s_, std::min(length_, s_ + cfg_.search_window));
      if (length_ - s <= cfg_.arrival_distance) {
        s = length_;
        holding = true;
      }
    }
    const PathPoint<Scalar> c = point_at(s);
    const Vec3<Scalar> e = p_W - c.p_W;
    const Scalar e_along = e.dot(c.tangent_W);
    const Vec3<Scalar> e_cross = e - e_along * c.tangent_W;
    // A position so far away (1e300 m) that its error overflows: rejected, nothing changed
    // (found by tests/fuzz/fuzz_guidance.cpp: kOk with NaN errors).
    if (!is_finite(e_along) || !all_finite(e_cross)) return Status::kInvalidArgument;
    s_ = s;
    holding_ = holding;
    e_along_ = e_along;
    e_cross_ = e_cross;
    update_phase();
    return Status::kOk;
  }

  /// The reference tau ≥ 0 seconds ahead (negative tau is treated as 0): the path point the
  /// speed profile reaches from the current progress after tau, the profile speed along the
  /// tangent, and the feed-forward acceleration (tangential ramp + v²κ towards arc centres).
  PositionReference<Scalar> reference_at(Scalar tau) const noexcept override {
    PositionReference<Scalar> r;
    if (!has_path()) {
      const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
      r.p_W.setConstant(nan);
      r.v_W.setConstant(nan);
      r.a_W.setConstant(nan);
      r.yaw = nan;
      return r;
    }
    const Scalar s = holding_ ? length_ : advance(s_, tau > Scalar(0) ? tau : Scalar(0));
    const PathPoint<Scalar> c = point_at(s);
    r.p_W = c.p_W;
    r.tangent_W = c.tangent_W;
    r.yaw = cfg_.yaw;
    r.yaw_rate = Scalar(0);
    if (holding_ || s >= length_) {
      r.v_W.setZero();
      r.a_W.setZero();
      return r;
    }
    const int k = piece_index(s);
    const Scalar v = piece_speed(k, s);
    r.v_W = v * c.tangent_W;
    r.a_W = piece_acceleration(k, s) * c.tangent_W + (v * v) * c.curvature_W;
    return r;
  }

  // ---- state after the last update() ----------------------------------------------------
  bool has_path() const noexcept { return has_path_; }
  GuidancePhase phase() const noexcept { return phase_; }
  Scalar progress() const noexcept { return s_; }              ///< along-track progress s [m]
  Scalar length() const noexcept { return length_; }           ///< total arc length [m]
  Scalar remaining() const noexcept { return length_ - s_; }   ///< s_end − s [m]
  /// (I − t tᵀ)(p − p_ref): the vehicle's deviation perpendicular to the tangent [m].
  const Vec3<Scalar>& cross_track_error() const noexcept { return e_cross_; }
  /// tᵀ(p − p_ref): zero while following (closest point); non-zero when holding the end.
  Scalar along_track_error() const noexcept { return e_along_; }

  // ---- path queries (any s; clamped to [0, length]) ---------------------------------------
  PathPoint<Scalar> point_at(Scalar s) const noexcept;

  /// The speed profile v_ref(s) [m/s] (0 at and beyond the end).
  Scalar speed_at(Scalar s) const noexcept {
    if (!has_path() || n_prim_ == 0 || !(s < length_)) return Scalar(0);
    s = std::max(s, Scalar(0));
    return piece_speed(piece_index(s), s);
  }

  /// Arc length reached from s after tau seconds at the profile speed.
  Scalar advance(Scalar s, Scalar tau) const noexcept;

  /// Distance below which a waypoint merges into the previous kept one `p`: at least
  /// 2·kMinLength, so that a path of two or more kept points has a first line longer than
  /// kMinLength (a corner cuts at most half a segment), and the rounding of p's coordinates.
  static Scalar merge_distance(const Vec3<Scalar>& p) noexcept {
    return std::max(Scalar(2) * kMinLength,
                    Scalar(64) * std::numeric_limits<Scalar>::epsilon() * (Scalar(1) + p.cwiseAbs().maxCoeff()));
  }

  int waypoint_count() const noexcept { return n_wp_; }
  int primitive_count() const noexcept { return n_prim_; }

 private:
  struct Primitive {
    Vec3<Scalar> origin = Vec3<Scalar>::Zero();  // line: start point; arc: centre
    Vec3<Scalar> u = Vec3<Scalar>::UnitX();      // line: direction; arc: centre → start (unit)
    Vec3<Scalar> w = Vec3<Scalar>::UnitY();      // arc: tangent at its start
    Scalar radius = Scalar(0);
    Scalar s0 = Scalar(0);
    Scalar length = Scalar(0);
    bool is_arc = false;
  };
  // v² = v0² + 2·accel·(s − s0) on [s0, s1), accel ∈ {−a_max, 0, +a_max}; or the tail
  // v = k_arr (s_end − s).
  struct SpeedPiece {
    Scalar s0 = Scalar(0);
    Scalar s1 = Scalar(0);
    Scalar v0 = Scalar(0);
    Scalar accel = Scalar(0);
    bool tail = false;
  };

  static constexpr Scalar kTinySpeed = Scalar(1e-6);

  // ---------------------------------------------------------------- geometry
  void build_geometry(const Vec3<Scalar>* in, int count) noexcept;

  // ---------------------------------------------------------------- speed profile
  Scalar primitive_cap(int j) const noexcept;

  void build_profile() noexcept;

  void push_piece(Scalar s0, Scalar s1, Scalar v0, Scalar accel) noexcept;

  // Replaces the end of the profile by v = k (s_end − s) from the first s where that is
  // slower. Within the last primitive the set {k d ≤ v_ref} is one interval ending at s_end
  // (ramps up, cruise and the final √(2 a d) ramp each cross the decreasing k d at most once,
  // and continuity at piece junctions carries the inequality forward), so scan pieces and solve
  // k² x² = v0² + 2a (L_end − x − s0) for the remaining distance x in the first piece whose end
  // already satisfies it.
  void add_arrival_tail() noexcept;

  Scalar piece_speed(int k, Scalar s) const noexcept {
    const SpeedPiece& pc = piece_[static_cast<std::size_t>(k)];
    if (pc.tail) return cfg_.arrival_gain * std::max(length_ - s, Scalar(0));
    const Scalar v2 = pc.v0 * pc.v0 + Scalar(2) * pc.accel * (s - pc.s0);
    return std::sqrt(std::max(v2, Scalar(0)));
  }
  Scalar piece_acceleration(int k, Scalar s) const noexcept {
    const SpeedPiece& pc = piece_[static_cast<std::size_t>(k)];
    if (pc.tail) return -cfg_.arrival_gain * cfg_.arrival_gain * std::max(length_ - s, Scalar(0));
    return pc.accel;
  }

  // Index of the last element whose s0 ≤ s (so a junction belongs to the outgoing element).
  template <typename Array>
  static int last_start_at_or_before(const Array& arr, int n, Scalar s) noexcept {
    int lo = 0, hi = n - 1;
    while (lo < hi) {
      const int mid = (lo + hi + 1) / 2;
      if (arr[static_cast<std::size_t>(mid)].s0 <= s) lo = mid; else hi = mid - 1;
    }
    return lo;
  }
  int primitive_index(Scalar s) const noexcept { return last_start_at_or_before(prim_, n_prim_, s); }
  int piece_index(Scalar s) const noexcept { return last_start_at_or_before(piece_, n_piece_, s); }

  // ---------------------------------------------------------------- projection
  // Closest point of [s_lo, s_hi]: one candidate per primitive (closed form), then the EARLIEST
  // candidate whose squared distance is within rounding of the minimum. The tolerance is the
  // rounding of |p − c|² itself (≈ 2 ε |p| d), not a fraction of d², so that a slowly moving
  // vehicle still makes progress in float while exact ties (a 180° reversal, whose two legs
  // overlap) resolve to the smaller s, never to the later leg.
  Scalar project(const Vec3<Scalar>& p, Scalar s_lo, Scalar s_hi) const noexcept;

  void update_phase() noexcept {
    if (!has_path()) phase_ = GuidancePhase::kNoPath;
    else if (holding_) phase_ = GuidancePhase::kHolding;
    else if (s_ >= s_arrive_) phase_ = GuidancePhase::kArriving;
    else phase_ = GuidancePhase::kFollowing;
  }

  static constexpr Scalar kRelTol = Scalar(64) * std::numeric_limits<Scalar>::epsilon();
  static constexpr Scalar kMinLength = Scalar(256) * std::numeric_limits<Scalar>::epsilon();
  static constexpr Scalar kMinRadius = Scalar(1e-6);
  // Turns below this are straight on (their direction is rounding noise: the cross product of
  // two unit vectors is only accurate to a few ε).
  static constexpr Scalar kMinTurn = Scalar(1024) * std::numeric_limits<Scalar>::epsilon();

  Config cfg_;
  bool configured_ = false;
  std::array<Vec3<Scalar>, static_cast<std::size_t>(MaxWaypoints)> wp_{};
  std::array<Primitive, static_cast<std::size_t>(kMaxPrimitives)> prim_{};
  std::array<Scalar, static_cast<std::size_t>(kMaxPrimitives + 1)> knot_limit_{};
  std::array<Scalar, static_cast<std::size_t>(kMaxPrimitives + 1)> knot_f_{};
  std::array<Scalar, static_cast<std::size_t>(kMaxPrimitives + 1)> knot_b_{};
  std::array<SpeedPiece, static_cast<std::size_t>(kMaxPieces)> piece_{};
  Vec3<Scalar> single_point_ = Vec3<Scalar>::Zero();
  Vec3<Scalar> e_cross_ = Vec3<Scalar>::Zero();
  Scalar e_along_ = Scalar(0);
  Scalar length_ = Scalar(0);
  Scalar s_ = Scalar(0);
  Scalar s_arrive_ = Scalar(0);
  int n_wp_ = 0;
  int n_prim_ = 0;
  int n_piece_ = 0;
  bool has_path_ = false;
  bool holding_ = false;
  GuidancePhase phase_ = GuidancePhase::kNoPath;
};

}  // namespace gust

#include "gust/control/detail/guidance_geometry.hpp"
#include "gust/control/detail/guidance_profile.hpp"
