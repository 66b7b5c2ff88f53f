// PathGuidance (guidance.hpp): the speed profile v_ref(s), a function of s only, built once per
// path: v_ref = min(v_cmd, arc limit √(a_lat r), corner limits, ±a_max ramps between them, and
// the arrival tail k_arr (s_end − s)); and advance(), which integrates ds/dt = v_ref(s)
// analytically (every piece has constant acceleration or is the exponential tail), so the MPC
// samples its horizon cheaply. Out-of-class definitions of PathGuidance's members; include
// guidance.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "gust/control/guidance.hpp"

namespace gust {

template <typename Scalar, int MaxWaypoints>
inline Scalar PathGuidance<Scalar, MaxWaypoints>::primitive_cap(int j) const noexcept {
  const Primitive& pr = prim_[static_cast<std::size_t>(j)];
  if (!pr.is_arc) return cfg_.speed;
  const Scalar v_lat = std::sqrt(cfg_.max_lateral_acceleration * pr.radius);
  return clamp(v_lat, cfg_.min_speed, cfg_.speed);
}

template <typename Scalar, int MaxWaypoints>
inline void PathGuidance<Scalar, MaxWaypoints>::build_profile() noexcept {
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

template <typename Scalar, int MaxWaypoints>
inline void PathGuidance<Scalar, MaxWaypoints>::push_piece(Scalar s0, Scalar s1, Scalar v0,
                                                          Scalar accel) noexcept {
  if (!(s1 - s0 > kMinLength)) return;
  GUST_ASSERT(n_piece_ < kMaxPieces, "speed profile: more than three pieces per primitive and the tail");
  if (n_piece_ >= kMaxPieces) return;
  SpeedPiece& pc = piece_[static_cast<std::size_t>(n_piece_++)];
  pc.s0 = s0;
  pc.s1 = s1;
  pc.v0 = v0;
  pc.accel = accel;
  pc.tail = false;
}

template <typename Scalar, int MaxWaypoints>
inline void PathGuidance<Scalar, MaxWaypoints>::add_arrival_tail() noexcept {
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

template <typename Scalar, int MaxWaypoints>
inline Scalar PathGuidance<Scalar, MaxWaypoints>::advance(Scalar s, Scalar tau) const noexcept {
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

}  // namespace gust
