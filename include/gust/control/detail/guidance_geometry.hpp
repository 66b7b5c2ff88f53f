// PathGuidance (guidance.hpp): the path's geometry. A polyline, optionally with every interior
// corner replaced by a tangent circular arc (corner_radius > 0): C¹ and parameterised exactly by
// arc length, so the point at s and the closest point in a window are closed form per
// primitive. Out-of-class definitions of PathGuidance's members; include guidance.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "gust/control/guidance.hpp"

namespace gust {

template <typename Scalar, int MaxWaypoints>
inline void PathGuidance<Scalar, MaxWaypoints>::build_geometry(const Vec3<Scalar>* in, int count) noexcept {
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
    const Vec3<Scalar> d_in = normalized(b - a);
    // Corner at b (if b is interior).
    Scalar t_cut = Scalar(0);
    Primitive arc;
    Vec3<Scalar> arc_end = b;
    Scalar corner_limit = inf;
    if (i + 2 < n_wp_) {
      const Vec3<Scalar>& c = wp_[static_cast<std::size_t>(i + 2)];
      const Vec3<Scalar> d_out = normalized(c - b);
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
    GUST_ASSERT(n_prim_ + (len > kMinLength) + arc.is_arc <= kMaxPrimitives,
                "path geometry: more than a line and an arc per waypoint");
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

template <typename Scalar, int MaxWaypoints>
inline Scalar PathGuidance<Scalar, MaxWaypoints>::project(const Vec3<Scalar>& p, Scalar s_lo,
                                                         Scalar s_hi) const noexcept {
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

template <typename Scalar, int MaxWaypoints>
inline auto PathGuidance<Scalar, MaxWaypoints>::point_at(Scalar s) const noexcept -> PathPoint<Scalar> {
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

}  // namespace gust
