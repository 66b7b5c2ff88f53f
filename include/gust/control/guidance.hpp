// Path-following guidance (paper §IV-B): a spatially parameterised path through waypoints, the
// vehicle's progress along it as the closest path point, and a reference velocity along the path
// tangent at a commanded speed. Because the reference is the closest point rather than a point
// moving in time, a large disturbance does not build up a position/velocity error the
// controller would later fly aggressively to catch up with (the paper's reason for choosing
// path following over trajectory tracking).
//
// Geometry: a polyline, optionally with every interior corner replaced by a tangent circular
// arc (corner_radius > 0): C¹ (tangent-continuous) and parameterised exactly by arc length, so
// the projection is closed form per primitive and "the distance covered in tau" is exact.
//
// Progress s is monotone: each update() searches only [s, s + search_window] of the path, so it
// never moves back and never jumps ahead to a later part of a path that comes back near itself
// (hairpins, figure-eights), as long as the window is shorter than the along-path distance
// between the two parts.
//
// Speed profile v_ref(s) (a function of s only, built once per path):
//   v_ref = min(v_cmd, arc limit √(a_lat r), corner limits, accel/decel ramps of a_max between
//               them, and the arrival tail k_arr·(s_end − s)),
// where the ramps are v² = v_k² ± 2 a_max (s − s_k) around every limit (a forward/backward pass
// over the primitive junctions), sharp corners are limited so the reference velocity jumps by
// at most max_corner_speed_jump, and the arrival tail is a proportional approach (v = k d)
// that joins the √(2 a_max d) ramp where they meet. On the tail the reference decays
// exponentially, and once the remaining distance d is below arrival_distance the guidance
// latches into holding the final point (v = 0). For a vehicle on the profile and a PID with
// k_p/k_d = k_arr, the P and D changes of that switch cancel (k_p d − k_d k_arr d = 0); only the
// tail's feed-forward −k_arr² d is dropped (≈ 0.02 m/s² with the defaults).
//
// reference_at(tau) integrates ds/dt = v_ref(s) from the current progress analytically (every
// profile piece has constant acceleration or is the exponential tail), so the MPC can sample its
// horizon tau = 0 … 2 s cheaply. Fixed capacity (template parameter), no allocation anywhere.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>

#include <Eigen/Core>

#include "gust/control/controller.hpp"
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
    Scalar arrival_gain = Scalar(1.5);             ///< k_arr of the tail v = k_arr d [1/s] (≈ k_p/k_d = 1.6 of the default PID horizontally)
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
  PathPoint<Scalar> point_at(Scalar s) const noexcept {
    PathPoint<Scalar> out;
    if (!has_path()) return out;
    if (n_prim_ == 0) {
      out.p_W = single_point_;
      out.tangent_W = Vec3<Scalar>::UnitZ();
      return out;
    }
    s = clamp(s, Scalar(0), length_);
    const Primitive& pr = prim_[static_cast<std::size_t>(primitive_index(s))];
    const Scalar sigma = clamp(s - pr.s0, Scalar(0), pr.length);
    if (!pr.is_arc) {
      out.p_W = pr.origin + sigma * pr.u;
      out.tangent_W = pr.u;
      out.curvature_W.setZero();
    } else {
      const Scalar th = sigma / pr.radius;
      const Scalar c = std::cos(th), sn = std::sin(th);
      const Vec3<Scalar> radial = c * pr.u + sn * pr.w;
      out.p_W = pr.origin + pr.radius * radial;
      out.tangent_W = -sn * pr.u + c * pr.w;
      out.curvature_W = -radial / pr.radius;
    }
    return out;
  }

  /// The speed profile v_ref(s) [m/s] (0 at and beyond the end).
  Scalar speed_at(Scalar s) const noexcept {
    if (!has_path() || n_prim_ == 0 || !(s < length_)) return Scalar(0);
    s = std::max(s, Scalar(0));
    return piece_speed(piece_index(s), s);
  }

  /// Arc length reached from s after tau seconds at the profile speed.
  Scalar advance(Scalar s, Scalar tau) const noexcept {
    if (!has_path() || n_prim_ == 0) return length_;
    s = clamp(s, Scalar(0), length_);
    Scalar t_left = tau;
    int k = piece_index(s);
    while (t_left > Scalar(0) && s < length_ && k < n_piece_) {
      const SpeedPiece& pc = piece_[static_cast<std::size_t>(k)];
      const Scalar v = piece_speed(k, s);
      if (pc.tail) {  // d(t) = d0 e^{−k t}
        return length_ - (length_ - s) * std::exp(-cfg_.arrival_gain * t_left);
      }
      const Scalar v_end = piece_speed(k, pc.s1);
      const Scalar a = pc.accel;
      Scalar t_piece;
      if (a == Scalar(0)) {
        t_piece = (pc.s1 - s) / std::max(v, kTinySpeed);
      } else {
        t_piece = (v_end - v) / a;
      }
      if (!(t_piece > t_left)) {  // the piece is left within tau (or t_piece is degenerate)
        t_left -= std::max(t_piece, Scalar(0));
        s = pc.s1;
        ++k;
        continue;
      }
      const Scalar ds = v * t_left + Scalar(0.5) * a * t_left * t_left;
      return std::min(s + std::max(ds, Scalar(0)), pc.s1);
    }
    return std::min(s, length_);
  }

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
  void build_geometry(const Vec3<Scalar>* in, int count) noexcept {
    // Merge points into the previous kept one (they have no usable direction).
    n_wp_ = 0;
    for (int i = 0; i < count; ++i) {
      if (n_wp_ > 0) {
        const Vec3<Scalar>& last = wp_[static_cast<std::size_t>(n_wp_ - 1)];
        if ((in[i] - last).norm() <= merge_distance(last)) continue;
      }
      wp_[static_cast<std::size_t>(n_wp_++)] = in[i];
    }
    has_path_ = true;
    n_prim_ = 0;
    length_ = Scalar(0);
    if (n_wp_ == 1) {
      single_point_ = wp_[0];
      knot_limit_[0] = Scalar(0);
      return;
    }
    const Scalar inf = std::numeric_limits<Scalar>::infinity();
    Vec3<Scalar> line_start = wp_[0];
    Scalar pending_knot_limit = inf;  // limit at the start of the next primitive
    for (int i = 0; i + 1 < n_wp_; ++i) {
      const Vec3<Scalar>& a = wp_[static_cast<std::size_t>(i)];
      const Vec3<Scalar>& b = wp_[static_cast<std::size_t>(i + 1)];
      const Vec3<Scalar> d_in = (b - a).normalized();
      // Corner at b (if b is interior).
      Scalar t_cut = Scalar(0);
      Primitive arc;
      Vec3<Scalar> arc_end = b;
      Scalar corner_limit = inf;
      if (i + 2 < n_wp_) {
        const Vec3<Scalar>& c = wp_[static_cast<std::size_t>(i + 2)];
        const Vec3<Scalar> d_out = (c - b).normalized();
        const Scalar cos_a = clamp(d_in.dot(d_out), Scalar(-1), Scalar(1));
        const Scalar sin_a = d_in.cross(d_out).norm();
        const Scalar alpha = std::atan2(sin_a, cos_a);  // turn angle in [0, π]
        if (alpha > kMinTurn) {
          bool rounded = false;
          if (cfg_.corner_radius > Scalar(0) && alpha < Scalar(EIGEN_PI) - kMinTurn) {
            const Scalar tan_half = std::tan(alpha / Scalar(2));
            const Scalar t_max = Scalar(0.5) * std::min((b - a).norm(), (c - b).norm());
            t_cut = std::min(cfg_.corner_radius * tan_half, t_max);
            const Scalar r = t_cut / tan_half;
            if (r > kMinRadius && r * alpha > kMinLength) {
              const Vec3<Scalar> n_in = (d_out - cos_a * d_in) / sin_a;  // ⊥ d_in, inside the turn
              const Vec3<Scalar> start = b - t_cut * d_in;
              arc.is_arc = true;
              arc.radius = r;
              arc.origin = start + r * n_in;
              arc.u = -n_in;
              arc.w = d_in;
              arc.length = r * alpha;
              arc_end = b + t_cut * d_out;
              rounded = true;
            }
          }
          if (!rounded) {
            t_cut = Scalar(0);
            // The reference velocity turns by α instantly: |Δv| = 2 v sin(α/2).
            corner_limit = std::max(cfg_.min_speed,
                                    cfg_.max_corner_speed_jump / (Scalar(2) * std::sin(alpha / Scalar(2))));
          }
        }
      }
      // Line from line_start to b − t_cut d_in.
      const Vec3<Scalar> line_end = b - t_cut * d_in;
      const Scalar len = (line_end - line_start).norm();
      if (len > kMinLength) {
        Primitive& ln = prim_[static_cast<std::size_t>(n_prim_)];
        ln = Primitive{};
        ln.origin = line_start;
        ln.u = (line_end - line_start) / len;
        ln.length = len;
        ln.s0 = length_;
        knot_limit_[static_cast<std::size_t>(n_prim_)] = pending_knot_limit;
        pending_knot_limit = inf;
        length_ += len;
        ++n_prim_;
      }
      if (arc.is_arc) {
        arc.s0 = length_;
        prim_[static_cast<std::size_t>(n_prim_)] = arc;
        knot_limit_[static_cast<std::size_t>(n_prim_)] = pending_knot_limit;
        pending_knot_limit = inf;
        length_ += arc.length;
        ++n_prim_;
        line_start = arc_end;
      } else {
        line_start = line_end;
        pending_knot_limit = std::min(pending_knot_limit, corner_limit);
      }
    }
    knot_limit_[static_cast<std::size_t>(n_prim_)] = Scalar(0);  // the end: stop
  }

  // ---------------------------------------------------------------- speed profile
  Scalar primitive_cap(int j) const noexcept {
    const Primitive& pr = prim_[static_cast<std::size_t>(j)];
    if (!pr.is_arc) return cfg_.speed;
    const Scalar v_lat = std::sqrt(cfg_.max_lateral_acceleration * pr.radius);
    return clamp(v_lat, cfg_.min_speed, cfg_.speed);
  }

  void build_profile() noexcept {
    n_piece_ = 0;
    s_arrive_ = length_;
    if (n_prim_ == 0) return;
    const Scalar A = cfg_.max_acceleration;
    const int M = n_prim_;
    // Knot speeds: forward (accelerate out of limits), backward (decelerate into them).
    auto& F = knot_f_;
    auto& B = knot_b_;
    const auto at = [](int i) { return static_cast<std::size_t>(i); };
    std::array<Scalar, kMaxPrimitives + 1> K{};
    for (int i = 0; i <= M; ++i) K[at(i)] = knot_limit_[at(i)];
    // The arrival tail must be reachable from the last junction.
    const Primitive& last = prim_[at(M - 1)];
    K[at(M - 1)] = std::min(K[at(M - 1)], cfg_.arrival_gain * last.length);
    F[0] = std::min(K[0], primitive_cap(0));
    for (int i = 1; i <= M; ++i) {
      Scalar f = std::min(K[at(i)], primitive_cap(i - 1));
      if (i < M) f = std::min(f, primitive_cap(i));
      f = std::min(f, std::sqrt(F[at(i - 1)] * F[at(i - 1)] + Scalar(2) * A * prim_[at(i - 1)].length));
      F[at(i)] = f;
    }
    B[at(M)] = K[at(M)];
    for (int i = M - 1; i >= 0; --i) {
      Scalar b = std::min(K[at(i)], primitive_cap(i));
      if (i > 0) b = std::min(b, primitive_cap(i - 1));
      b = std::min(b, std::sqrt(B[at(i + 1)] * B[at(i + 1)] + Scalar(2) * A * prim_[at(i)].length));
      B[at(i)] = b;
    }
    for (int j = 0; j < M; ++j) {
      const Primitive& pr = prim_[at(j)];
      const Scalar W0 = std::min(F[at(j)], B[at(j)]);
      const Scalar W1 = std::min(F[at(j + 1)], B[at(j + 1)]);
      const Scalar V = primitive_cap(j);
      const Scalar L = pr.length;
      const Scalar s_up = (V * V - W0 * W0) / (Scalar(2) * A);
      const Scalar s_dn = L - (V * V - W1 * W1) / (Scalar(2) * A);
      if (s_up < s_dn) {
        push_piece(pr.s0, pr.s0 + s_up, W0, A);
        push_piece(pr.s0 + s_up, pr.s0 + s_dn, V, Scalar(0));
        push_piece(pr.s0 + s_dn, pr.s0 + L, V, -A);
      } else {
        const Scalar s_x = clamp(L / Scalar(2) + (W1 * W1 - W0 * W0) / (Scalar(4) * A), Scalar(0), L);
        push_piece(pr.s0, pr.s0 + s_x, W0, A);
        push_piece(pr.s0 + s_x, pr.s0 + L,
                   std::sqrt(std::max(Scalar(0), W0 * W0 + Scalar(2) * A * s_x)), -A);
      }
    }
    if (n_piece_ == 0) push_piece(Scalar(0), length_, std::max(F[0], kTinySpeed), Scalar(0));
    piece_[at(n_piece_ - 1)].s1 = length_;  // exact end, whatever the rounding
    add_arrival_tail();
    // Start of the final monotone slow-down: the trailing run of decelerating pieces.
    int k = n_piece_ - 1;
    while (k > 0 && (piece_[at(k - 1)].tail || piece_[at(k - 1)].accel < Scalar(0))) --k;
    s_arrive_ = piece_[at(k)].s0;
  }

  void push_piece(Scalar s0, Scalar s1, Scalar v0, Scalar accel) noexcept {
    if (!(s1 - s0 > kMinLength)) return;
    SpeedPiece& pc = piece_[static_cast<std::size_t>(n_piece_++)];
    pc.s0 = s0;
    pc.s1 = s1;
    pc.v0 = v0;
    pc.accel = accel;
    pc.tail = false;
  }

  // Replaces the end of the profile by v = k (s_end − s) from the first s where that is
  // slower. Within the last primitive the set {k d ≤ v_ref} is one interval ending at s_end
  // (ramps up, cruise and the final √(2 a d) ramp each cross the decreasing k d at most once,
  // and continuity at piece junctions carries the inequality forward), so scan pieces and solve
  // k² x² = v0² + 2a (L_end − x − s0) for the remaining distance x in the first piece whose end
  // already satisfies it.
  void add_arrival_tail() noexcept {
    const Scalar k = cfg_.arrival_gain;
    const Scalar s_last = prim_[static_cast<std::size_t>(n_prim_ - 1)].s0;
    int first = n_piece_ - 1;
    for (int i = 0; i < n_piece_; ++i) {
      const SpeedPiece& pc = piece_[static_cast<std::size_t>(i)];
      if (pc.s1 <= s_last + kMinLength) continue;
      if (k * (length_ - pc.s1) <= piece_speed(i, pc.s1) * (Scalar(1) + kRelTol)) {
        first = i;
        break;
      }
    }
    SpeedPiece& pc = piece_[static_cast<std::size_t>(first)];
    const Scalar a = pc.accel;
    const Scalar c = pc.v0 * pc.v0 + Scalar(2) * a * (length_ - pc.s0);
    const Scalar x = (-a + std::sqrt(std::max(Scalar(0), a * a + k * k * c))) / (k * k);
    const Scalar s_tail = clamp(length_ - x, pc.s0, pc.s1);
    int n = first;
    if (s_tail - pc.s0 > kMinLength) {
      pc.s1 = s_tail;
      ++n;
    }
    SpeedPiece& tail = piece_[static_cast<std::size_t>(n)];
    tail.s0 = n == first ? pc.s0 : s_tail;
    tail.s1 = length_;
    tail.v0 = k * (length_ - tail.s0);
    tail.accel = Scalar(0);
    tail.tail = true;
    n_piece_ = n + 1;
  }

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
  Scalar project(const Vec3<Scalar>& p, Scalar s_lo, Scalar s_hi) const noexcept {
    std::array<Scalar, static_cast<std::size_t>(kMaxPrimitives + 1)> cand_s{};
    std::array<Scalar, static_cast<std::size_t>(kMaxPrimitives + 1)> cand_d2{};
    int n = 0;
    cand_s[0] = s_lo;
    cand_d2[0] = (p - point_at(s_lo).p_W).squaredNorm();
    n = 1;
    for (int j = primitive_index(s_lo); j < n_prim_; ++j) {
      const Primitive& pr = prim_[static_cast<std::size_t>(j)];
      if (pr.s0 > s_hi) break;
      const Scalar lo = std::max(s_lo - pr.s0, Scalar(0));
      const Scalar hi = std::min(s_hi - pr.s0, pr.length);
      if (hi < lo) continue;
      Scalar sigma;
      if (!pr.is_arc) {
        sigma = clamp((p - pr.origin).dot(pr.u), lo, hi);
      } else {
        const Vec3<Scalar> d = p - pr.origin;
        const Scalar x = d.dot(pr.u), y = d.dot(pr.w);
        const Scalar th_lo = lo / pr.radius, th_hi = hi / pr.radius;
        Scalar th = th_lo;  // on the arc's axis every point is equally close: least progress
        if (x * x + y * y > kMinRadius * kMinRadius) {
          const Scalar th_star = std::atan2(y, x);
          if (th_star >= th_lo && th_star <= th_hi) {
            th = th_star;
          } else {  // the distance grows with the angle away from th_star
            th = std::abs(wrap_pi(th_star - th_lo)) <= std::abs(wrap_pi(th_star - th_hi)) ? th_lo
                                                                                               : th_hi;
          }
        }
        sigma = clamp(th * pr.radius, lo, hi);
      }
      const Scalar s = std::max(pr.s0 + sigma, s_lo);
      cand_s[static_cast<std::size_t>(n)] = s;
      cand_d2[static_cast<std::size_t>(n)] = (p - point_at(s).p_W).squaredNorm();
      ++n;
    }
    Scalar d2_min = cand_d2[0];
    for (int i = 1; i < n; ++i) d2_min = std::min(d2_min, cand_d2[static_cast<std::size_t>(i)]);
    const Scalar scale = Scalar(1) + p.cwiseAbs().maxCoeff() + std::sqrt(d2_min);
    const Scalar eps = std::numeric_limits<Scalar>::epsilon();
    const Scalar tol = Scalar(16) * eps * scale * (std::sqrt(d2_min) + Scalar(16) * eps * scale);
    Scalar best = s_hi;
    for (int i = 0; i < n; ++i)
      if (cand_d2[static_cast<std::size_t>(i)] <= d2_min + tol)
        best = std::min(best, cand_s[static_cast<std::size_t>(i)]);
    return std::max(best, s_lo);
  }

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
