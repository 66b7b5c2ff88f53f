// Tests of gust/control/guidance.hpp: closest-point projection on straight lines, sharp and
// rounded corners; monotone progress on self-approaching paths (hairpin, 180° reversal,
// figure-eight — and that the search window is what prevents the jump); the speed profile
// (cruise, corner and arc limits, ramps, the arrival tail) against closed forms; hover at the
// end; cross-track error; horizon sampling against a numerical integration of ds/dt = v(s);
// bad input; float.
#include <catch2/catch.hpp>

#include "helpers/config_check.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include "gust/control/guidance.hpp"
#include "helpers/random.hpp"

template class gust::PathGuidance<float, 8>;
template class gust::PathGuidance<double, 16>;

namespace {
using V = Eigen::Vector3d;
using G = gust::PathGuidance<double, 16>;

G::Config config(double speed = 0.5, double radius = 0.0) {
  G::Config c;
  c.speed = speed;
  c.corner_radius = radius;
  return c;
}

// Left normal (in the horizontal plane) of a horizontal tangent.
V left_of(const V& t) { return V::UnitZ().cross(t).normalized(); }

// True when the path is straight on [s − margin, s + margin] (no corner or arc nearby).
bool straight_around(const G& g, double s, double margin) {
  const V t = g.point_at(s).tangent_W;
  for (int i = -8; i <= 8; ++i)
    if ((g.point_at(s + margin * i / 8.0).tangent_W - t).norm() > 1e-9) return false;
  return true;
}

struct FollowResult {
  double worst_straight = 0.0;  // max |progress − s_true| on straight stretches (margin from corners)
  double worst_ahead = 0.0;     // max (progress − s_true) anywhere
};

// Drives a point along the path geometry at `speed` with a left offset and noise, updating the
// guidance every dt. Near a corner a point offset to the inside is legitimately closer to the
// next leg (the closest point cuts the corner by up to offset / tan(interior angle / 2)), so the
// tight measure is taken only on straight stretches; a jump to a later part of the path shows
// in worst_ahead.
FollowResult follow(G& g, double speed, double offset, double noise, unsigned seed, double margin) {
  gust_test::Rng rng(seed);
  const double dt = 0.01;
  FollowResult r;
  double last = 0.0;
  for (double s_true = 0.0; s_true <= g.length(); s_true += speed * dt) {
    const auto c = g.point_at(s_true);
    const V p = c.p_W + offset * left_of(c.tangent_W) + rng.vec<3>(-noise, noise);
    REQUIRE(g.update(p) == gust::Status::kOk);
    REQUIRE(g.progress() >= last);  // monotone
    last = g.progress();
    if (g.phase() == gust::GuidancePhase::kHolding) break;
    if (straight_around(g, s_true, margin))
      r.worst_straight = std::max(r.worst_straight, std::abs(g.progress() - s_true));
    r.worst_ahead = std::max(r.worst_ahead, g.progress() - s_true);
  }
  return r;
}
}  // namespace

TEST_CASE("straight line: projection, cross-track error, reference along the tangent", "[control][guidance]") {
  G g(config(0.5));
  REQUIRE(g.set_path({V(0, 0, 1), V(4, 0, 1)}) == gust::Status::kOk);
  CHECK(g.length() == Approx(4.0));
  CHECK(g.phase() == gust::GuidancePhase::kFollowing);

  // The window (1 m) caps how far one update can advance.
  REQUIRE(g.update(V(1.7, 0.3, 1.1)) == gust::Status::kOk);
  CHECK(g.progress() == Approx(1.0));
  REQUIRE(g.update(V(1.7, 0.3, 1.1)) == gust::Status::kOk);
  CHECK(g.progress() == Approx(1.7));
  CHECK((g.cross_track_error() - V(0, 0.3, 0.1)).norm() < 1e-12);
  CHECK(std::abs(g.along_track_error()) < 1e-12);

  const auto r = g.reference_at(0.0);
  CHECK((r.p_W - V(1.7, 0, 1)).norm() < 1e-12);
  CHECK((r.v_W - V(0.5, 0, 0)).norm() < 1e-12);
  CHECK(r.a_W.norm() < 1e-12);
  CHECK((r.tangent_W - V::UnitX()).norm() < 1e-12);
  CHECK((gust::cross_track_error(V(1.7, 0.3, 1.1), r) - g.cross_track_error()).norm() < 1e-12);
  CHECK((gust::cross_track_projector(r) * V(1, 2, 3) - V(0, 2, 3)).norm() < 1e-12);

  // Moving back does not move the progress back.
  REQUIRE(g.update(V(0.5, 0, 1)) == gust::Status::kOk);
  CHECK(g.progress() == Approx(1.7));
  CHECK(g.along_track_error() == Approx(-1.2));
}

TEST_CASE("speed profile on a straight line matches the closed form", "[control][guidance]") {
  // v_cmd = 0.5, k = 1.5: cruise until k d = v_cmd, then the tail v = k d.
  {
    G g(config(0.5));
    REQUIRE(g.set_path({V(0, 0, 0), V(4, 0, 0)}) == gust::Status::kOk);
    const double k = g.config().arrival_gain;
    for (double s = 0; s < 4.0; s += 0.01) {
      const double d = 4.0 - s;
      CHECK(g.speed_at(s) == Approx(std::min(0.5, k * d)).margin(1e-12));
    }
    CHECK(g.speed_at(4.0) == 0.0);
    CHECK(g.advance(0.0, 2.0) == Approx(1.0));
    // On the tail the remaining distance decays as e^{−k t}.
    CHECK(4.0 - g.advance(3.8, 1.3) == Approx(0.2 * std::exp(-k * 1.3)));
  }
  // v_cmd = 2: cruise, then the √(2 a d) ramp, then the tail below d* = 2a/k².
  {
    G g(config(2.0));
    REQUIRE(g.set_path({V(0, 0, 0), V(0, 0, 10)}) == gust::Status::kOk);
    const double a = g.config().max_acceleration, k = g.config().arrival_gain;
    const double d_star = 2 * a / (k * k);
    for (double s = 0; s < 10.0; s += 0.01) {
      const double d = 10.0 - s;
      const double expect = std::min({2.0, std::sqrt(2 * a * d), k * d});
      CHECK(g.speed_at(s) == Approx(expect).margin(1e-12));
    }
    // The switch to the tail is where the two meet, so v is continuous there.
    CHECK(g.speed_at(10.0 - d_star - 1e-9) == Approx(g.speed_at(10.0 - d_star + 1e-9)).margin(1e-8));
    // Tangential feed-forward: −a on the ramp, −k² d on the tail.
    g.reset(10.0 - 1.5);
    CHECK(g.reference_at(0).a_W.z() == Approx(-a));
    g.reset(10.0 - 0.5);
    CHECK(g.reference_at(0).a_W.z() == Approx(-k * k * 0.5));
    CHECK(g.phase() == gust::GuidancePhase::kArriving);
  }
}

TEST_CASE("sharp corner: junction belongs to the outgoing leg, speed limited by the velocity jump",
          "[control][guidance]") {
  G g(config(0.5));
  REQUIRE(g.set_path({V(0, 0, 0), V(2, 0, 0), V(2, 2, 0)}) == gust::Status::kOk);
  CHECK(g.primitive_count() == 2);
  const double jump = g.config().max_corner_speed_jump;
  const double v_c = jump / (2 * std::sin(M_PI / 4));
  CHECK(g.speed_at(2.0) == Approx(v_c));
  CHECK(g.speed_at(2.0 - 1e-9) == Approx(v_c).margin(1e-6));
  // The reference velocity vector jumps by at most max_corner_speed_jump.
  g.reset(2.0 - 1e-9);
  const V v_in = g.reference_at(0).v_W;
  g.reset(2.0);
  const V v_out = g.reference_at(0).v_W;
  CHECK((v_out - v_in).norm() <= jump + 1e-6);
  CHECK((g.point_at(2.0).tangent_W - V::UnitY()).norm() < 1e-12);
  CHECK((g.point_at(2.0 - 1e-6).tangent_W - V::UnitX()).norm() < 1e-12);
  // Ramps of a_max into and out of the corner.
  const double a = g.config().max_acceleration;
  CHECK(g.speed_at(1.95) == Approx(std::sqrt(v_c * v_c + 2 * a * 0.05)));
  CHECK(g.speed_at(2.05) == Approx(std::sqrt(v_c * v_c + 2 * a * 0.05)));

  // A vehicle overshooting the corner on its outside projects onto the corner, outgoing tangent,
  // so the reference turns it round the corner instead of holding it off the path.
  g.reset(1.9);
  REQUIRE(g.update(V(2.1, -0.1, 0)) == gust::Status::kOk);
  CHECK(g.progress() == Approx(2.0));
  CHECK(g.reference_at(0).v_W.y() > 0);
  REQUIRE(g.update(V(2.05, 0.3, 0)) == gust::Status::kOk);
  CHECK(g.progress() == Approx(2.3));
  CHECK((g.cross_track_error() - V(0.05, 0, 0)).norm() < 1e-12);
}

TEST_CASE("rounded corners: C1 geometry, exact arc length, arc speed limit", "[control][guidance]") {
  auto c = config(0.5, 0.3);
  c.max_lateral_acceleration = 0.1;  // arc limit √(0.1 · 0.3) ≈ 0.17 m/s
  G g(c);
  REQUIRE(g.set_path({V(0, 0, 1), V(2, 0, 1), V(2, 2, 1), V(0, 2, 1)}) == gust::Status::kOk);
  CHECK(g.primitive_count() == 5);
  const double r = 0.3;
  CHECK(g.length() == Approx(6.0 - 4 * r + M_PI * r));
  const double v_arc = std::sqrt(0.1 * r);
  const double h = 1e-4;
  double max_speed_on_arcs = 0.0;
  for (double s = h; s < g.length() - h; s += 0.005) {
    const auto p0 = g.point_at(s - h), p1 = g.point_at(s), p2 = g.point_at(s + h);
    // Arc-length parameterisation and tangent = dp/ds (no kink anywhere: C¹).
    CHECK((p2.p_W - p0.p_W).norm() == Approx(2 * h).epsilon(1e-6));
    CHECK(((p2.p_W - p0.p_W) / (2 * h) - p1.tangent_W).norm() < 1e-5);
    CHECK((p2.tangent_W - p0.tangent_W).norm() < 2 * h / r + 1e-9);
    // Curvature vector = d²p/ds² where it is smooth.
    if ((p0.curvature_W - p2.curvature_W).norm() < 1e-12) {
      const V kappa_fd = (p2.p_W - 2 * p1.p_W + p0.p_W) / (h * h);
      CHECK((kappa_fd - p1.curvature_W).norm() < 1e-3);
    }
    if (p1.curvature_W.norm() > 0) {
      CHECK(p1.curvature_W.norm() == Approx(1 / r));
      max_speed_on_arcs = std::max(max_speed_on_arcs, g.speed_at(s));
      g.reset(s);
      const auto ref = g.reference_at(0);
      CHECK(ref.a_W.dot(p1.curvature_W.normalized()) <= c.max_lateral_acceleration + 1e-9);
    }
  }
  CHECK(max_speed_on_arcs == Approx(v_arc));
  // The rounded path passes within (√2 − 1) r of the corner, as a tangent circle does.
  double closest = 1e9;
  for (double s = 0; s < g.length(); s += 1e-3) closest = std::min(closest, (g.point_at(s).p_W - V(2, 0, 1)).norm());
  CHECK(closest == Approx((std::sqrt(2.0) - 1) * r).epsilon(1e-4));
}

TEST_CASE("speed profile is continuous and respects every limit on random paths", "[control][guidance]") {
  gust_test::Rng rng(3);
  for (int trial = 0; trial < 40; ++trial) {
    auto c = config(rng.uniform(0.2, 3.0), trial % 2 == 0 ? 0.0 : rng.uniform(0.05, 1.0));
    c.max_acceleration = rng.uniform(0.5, 3.0);
    c.arrival_gain = rng.uniform(0.5, 3.0);
    G g(c);
    std::vector<V> wps;
    V p = V::Zero();
    const int n = rng.integer(2, 12);
    for (int i = 0; i < n; ++i) {
      wps.push_back(p);
      p += rng.vec<3>(-2, 2);
    }
    REQUIRE(g.set_path(wps.data(), n) == gust::Status::kOk);
    // Contiguous steps: a jump anywhere breaks the |v dv/ds| bound of the step containing it.
    const double h = 1e-4;
    const double A = c.max_acceleration, k = c.arrival_gain;
    for (double s = 0; s + h < g.length(); s += h) {
      const double v0 = g.speed_at(s), v1 = g.speed_at(s + h);
      CHECK(v0 <= c.speed + 1e-12);
      CHECK(v0 > 0.0);
      // |dv/dt| = |v dv/ds| ≤ a_max on the ramps; the tail decelerates at k v.
      const double dvdt = 0.5 * (v1 * v1 - v0 * v0) / h;
      CHECK(std::abs(dvdt) <= std::max(A, k * v0) * (1 + 1e-3) + 1e-6);
    }
    CHECK(g.speed_at(g.length()) == 0.0);
  }
}

TEST_CASE("a short final leg after a fast corner reaches the arrival tail without a speed jump",
          "[control][guidance]") {
  // The corner arc allows √(a_lat r) ≈ 0.32 m/s, but the 5 cm final leg's tail starts at
  // k · 0.05 = 0.075 m/s: the junction speed must already be capped by the tail.
  auto c = config(1.0, 0.3);
  G g(c);
  REQUIRE(g.set_path({V(0, 0, 0), V(3, 0, 0), V(3, 0.1, 0)}) == gust::Status::kOk);
  REQUIRE(g.primitive_count() == 3);
  // Contiguous sampling, so a jump at any point is seen; |dv/ds| = a/v ≤ 14 /m here.
  const double h = 1e-5;
  double worst_jump = 0.0;
  for (double s = 2.5; s + h < g.length(); s += h)
    worst_jump = std::max(worst_jump, std::abs(g.speed_at(s + h) - g.speed_at(s)));
  CHECK(worst_jump < 1e-3);
  CHECK(g.speed_at(g.length() - 0.05) == Approx(c.arrival_gain * 0.05).margin(1e-9));
}

TEST_CASE("hairpin: progress stays on its leg although the other leg is within the window",
          "[control][guidance]") {
  for (double radius : {0.0, 0.15}) {
    G g(config(0.5, radius));
    REQUIRE(g.set_path({V(0, 0, 0), V(3, 0, 0), V(3, 0.4, 0), V(0, 0.4, 0)}) == gust::Status::kOk);
    // Offset 0.12 m towards the other leg (gap 0.4 m) plus ±1 cm noise.
    const FollowResult r = follow(g, 0.5, 0.12, 0.01, 17, 0.3);
    CHECK(r.worst_straight < 0.03);
    // Cutting the two inside corners gains at most 2 × 0.12 m; the return leg would be ≥ 0.4 m
    // ahead even right at the turn (and 1 m ahead 0.3 m before it).
    CHECK(r.worst_ahead < 0.3);
  }
}

TEST_CASE("180-degree reversal: out and back along the same line", "[control][guidance]") {
  G g(config(0.5, 0.3));  // a reversal cannot be rounded: it stays a sharp corner
  REQUIRE(g.set_path({V(0, 0, 0), V(2, 0, 0), V(0, 0, 0)}) == gust::Status::kOk);
  CHECK(g.primitive_count() == 2);
  CHECK(g.speed_at(2.0) == Approx(std::max(g.config().min_speed, g.config().max_corner_speed_jump / 2)));
  // Both legs are the same line: every point is a tie, and the earliest (outgoing) one wins
  // until the turn, then the return leg.
  const FollowResult r = follow(g, 0.5, 0.05, 0.0, 1, 0.0);
  CHECK(r.worst_straight < 1e-6);
}

TEST_CASE("figure-eight: the search window is what prevents jumping to the crossing branch",
          "[control][guidance]") {
  // Diagonal (0,0)→(2,2) and anti-diagonal (2,0)→(0,2) cross at (1,1), 90°, 4.8 m apart in s.
  const V w[] = {V(0, 0, 0), V(2, 2, 0), V(2, 0, 0), V(0, 2, 0), V(0, 0, 0)};
  for (double radius : {0.0, 0.2}) {
    G g(config(0.5, radius));
    REQUIRE(g.set_path(w, 5) == gust::Status::kOk);
    // Offset 0.1 m to the left: at the first pass of the crossing the vehicle is ON the other
    // branch. The crossing (s = 1.41 and 6.24) is on straight stretches, so it is measured.
    CHECK(straight_around(g, std::sqrt(8.0) / 2, 0.5));
    const FollowResult r = follow(g, 0.5, 0.1, 0.0, 2, 0.5);
    CHECK(r.worst_straight < 0.02);
    CHECK(r.worst_ahead < 0.5);  // the 45° inside corner at (0, 2) is cut by up to 0.48 m

    auto c = config(0.5, radius);
    c.search_window = 100.0;  // the whole path: the global closest point wins
    G greedy(c);
    REQUIRE(greedy.set_path(w, 5) == gust::Status::kOk);
    CHECK(follow(greedy, 0.5, 0.1, 0.0, 2, 0.5).worst_ahead > 1.0);
  }
}

TEST_CASE("arrival: slow-down, latch into holding, hover at the final point", "[control][guidance]") {
  G g(config(0.5));
  REQUIRE(g.set_path({V(0, 0, 1), V(1, 0, 1)}) == gust::Status::kOk);
  // A vehicle that moves exactly with the reference.
  V p(0, 0, 1);
  const double dt = 0.01;
  bool saw_arriving = false;
  double t_hold = -1;
  for (int i = 0; i < 1000 && t_hold < 0; ++i) {
    REQUIRE(g.update(p) == gust::Status::kOk);
    if (g.phase() == gust::GuidancePhase::kArriving) saw_arriving = true;
    if (g.phase() == gust::GuidancePhase::kHolding) t_hold = i * dt;
    p += g.reference_at(0).v_W * dt;
  }
  CHECK(saw_arriving);
  // Cruise to d = v/k, then the exponential tail down to arrival_distance.
  const double k = g.config().arrival_gain, v = 0.5, d_a = g.config().arrival_distance;
  const double t_expect = (1.0 - v / k) / v + std::log((v / k) / d_a) / k;
  CHECK(t_hold == Approx(t_expect).margin(0.05));
  CHECK(g.progress() == g.length());
  for (double tau : {0.0, 0.5, 2.0}) {
    const auto r = g.reference_at(tau);
    CHECK((r.p_W - V(1, 0, 1)).norm() < 1e-12);
    CHECK(r.v_W.norm() == 0.0);
    CHECK(r.a_W.norm() == 0.0);
  }
  // Beyond the end: the along-track error is what the position controller acts on.
  REQUIRE(g.update(V(1.2, 0.1, 1)) == gust::Status::kOk);
  CHECK(g.along_track_error() == Approx(0.2));
  CHECK((g.cross_track_error() - V(0, 0.1, 0)).norm() < 1e-12);
  CHECK(g.phase() == gust::GuidancePhase::kHolding);
}

TEST_CASE("horizon sampling matches integrating ds/dt = v(s)", "[control][guidance]") {
  auto c = config(1.2, 0.4);
  c.max_lateral_acceleration = 1.0;
  G g(c);
  REQUIRE(g.set_path({V(0, 0, 1), V(3, 0, 1), V(3, 2, 2), V(1, 3, 2), V(1, 3, 0.5), V(0, 0, 0.5)}) ==
          gust::Status::kOk);
  const auto rk4 = [&](double s, double tau) {
    const int n = 20000;
    const double h = tau / n;
    for (int i = 0; i < n; ++i) {
      const double k1 = g.speed_at(s), k2 = g.speed_at(s + 0.5 * h * k1), k3 = g.speed_at(s + 0.5 * h * k2),
                   k4 = g.speed_at(s + h * k3);
      s += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    return s;
  };
  gust_test::Rng rng(8);
  for (int i = 0; i < 30; ++i) {
    const double s0 = rng.uniform(0, g.length());
    const double tau = rng.uniform(0.05, 2.0);
    const double s_a = g.advance(s0, tau);
    CHECK(s_a == Approx(rk4(s0, tau)).margin(1e-6));
    // Semigroup: advancing in two parts is the same as in one.
    const double t1 = rng.uniform(0, tau);
    CHECK(g.advance(g.advance(s0, t1), tau - t1) == Approx(s_a).margin(1e-9));
  }
  // The MPC's horizon: tau = 0, 0.1, …, 2 s. Monotone, v = v(s(tau)) t, and a = dv/dtau
  // wherever the acceleration does not jump (piece junctions).
  g.reset(0.5);
  double last_s = -1;
  int fd_checked = 0;
  for (int k = 0; k <= 20; ++k) {
    const double tau = 0.1 * k;
    const auto r = g.reference_at(tau);
    const double s = g.advance(g.progress(), tau);
    CHECK(s >= last_s);
    last_s = s;
    CHECK((r.p_W - g.point_at(s).p_W).norm() < 1e-12);
    CHECK((r.v_W - g.speed_at(s) * g.point_at(s).tangent_W).norm() < 1e-12);
    const double h = 1e-5;
    const auto rm = g.reference_at(tau + 0.1 - h), rp = g.reference_at(tau + 0.1 + h),
               r0 = g.reference_at(tau + 0.1);
    if ((rm.a_W - rp.a_W).norm() < 1e-3) {
      CHECK(((rp.v_W - rm.v_W) / (2 * h) - r0.a_W).norm() < 1e-4);
      ++fd_checked;
    }
  }
  CHECK(fd_checked >= 15);
}

TEST_CASE("set_path input checks, single waypoint, duplicates", "[control][guidance]") {
  G g(config());
  CHECK(g.phase() == gust::GuidancePhase::kNoPath);
  CHECK(g.update(V::Zero()) == gust::Status::kNotInitialized);
  const auto r = g.reference_at(0);
  CHECK_FALSE(gust::all_finite(r.p_W));  // no path: NaN, which controllers reject

  CHECK(g.set_path(nullptr, 0) == gust::Status::kInvalidArgument);
  std::vector<V> many(17, V::Zero());
  CHECK(g.set_path(many.data(), 17) == gust::Status::kInvalidArgument);

  REQUIRE(g.set_path({V(0, 0, 0), V(1, 0, 0)}) == gust::Status::kOk);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(g.set_path({V(0, 0, 0), V(nan, 0, 0)}) == gust::Status::kNanInput);
  CHECK(g.length() == Approx(1.0));  // old path kept

  REQUIRE(g.update(V(0.3, 0, 0)) == gust::Status::kOk);
  CHECK(g.update(V(nan, 0, 0)) == gust::Status::kNanInput);
  CHECK(g.progress() == Approx(0.3));

  REQUIRE(g.set_path({V(0, 0, 0), V(0, 0, 0), V(1, 0, 0), V(1, 0, 0)}) == gust::Status::kOk);
  CHECK(g.primitive_count() == 1);
  CHECK(g.waypoint_count() == 2);

  REQUIRE(g.set_path({V(1, 2, 3)}) == gust::Status::kOk);
  CHECK(g.phase() == gust::GuidancePhase::kHolding);
  REQUIRE(g.update(V(1, 2, 2)) == gust::Status::kOk);
  const auto h = g.reference_at(1.0);
  CHECK((h.p_W - V(1, 2, 3)).norm() == 0.0);
  CHECK(h.v_W.norm() == 0.0);
  CHECK((h.tangent_W - V::UnitZ()).norm() == 0.0);
  CHECK((g.cross_track_error()).norm() == 0.0);  // the tangent is vertical: all along-track
  CHECK(g.along_track_error() == Approx(-1.0));
}

TEST_CASE("set_speed and set_yaw", "[control][guidance]") {
  G g(config(0.5));
  REQUIRE(g.set_path({V(0, 0, 0), V(10, 0, 0)}) == gust::Status::kOk);
  g.reset(3.0);
  REQUIRE(g.set_speed(1.0) == gust::Status::kOk);
  CHECK(g.progress() == 3.0);
  CHECK(g.reference_at(0).v_W.x() == Approx(1.0));
  CHECK(g.set_speed(0.0) == gust::Status::kInvalidArgument);
  CHECK(g.set_speed(std::numeric_limits<double>::infinity()) == gust::Status::kNanInput);
  REQUIRE(g.set_yaw(1.25) == gust::Status::kOk);
  CHECK(g.reference_at(0.5).yaw == 1.25);
}

TEST_CASE("guidance config validation names the bad field", "[control][guidance]") {
  G::Config c;
  CHECK(c.validate().ok());
  c.min_speed = 1.0;  // > speed
  CHECK(c.validate().message().find("guidance.min_speed") != std::string::npos);
  c = {};
  c.search_window = 0;
  CHECK(c.validate().message().find("guidance.search_window") != std::string::npos);
  c = {};
  c.corner_radius = -0.1;
  CHECK(c.validate().message().find("guidance.corner_radius") != std::string::npos);
  gust_test::check_unconfigured(G(c), "guidance.corner_radius");
  G g(c);
  CHECK(g.set_path({Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX()}) == gust::Status::kInvalidConfig);
  CHECK(g.update(Eigen::Vector3d::Zero()) == gust::Status::kInvalidConfig);
}

TEST_CASE("float guidance follows a rounded path", "[control][guidance][float]") {
  using GF = gust::PathGuidance<float, 8>;
  GF::Config c;
  c.corner_radius = 0.3f;
  GF g(c);
  using VF = Eigen::Vector3f;
  REQUIRE(g.set_path({VF(0, 0, 1), VF(3, 0, 1), VF(3, 3, 1)}) == gust::Status::kOk);
  float last = 0;
  for (float s_true = 0; s_true < g.length() - 0.1f; s_true += 0.005f) {
    const VF p = g.point_at(s_true).p_W + VF(0, 0, 0.05f);
    REQUIRE(g.update(p) == gust::Status::kOk);
    CHECK(g.progress() >= last);
    last = g.progress();
    CHECK(std::abs(g.progress() - s_true) < 1e-3f);
  }
}

// Found by tests/fuzz/fuzz_guidance.cpp: update() far out along a diagonal path returned kOk
// with inf/NaN errors (e·t overflowed); such a position is now rejected, nothing changed.
TEST_CASE("a position whose errors overflow is rejected", "[control][guidance]") {
  const double big = std::numeric_limits<double>::max();
  G g;
  const V wp[2] = {V(0, 0, 1), V(3, 3, 1)};
  REQUIRE(g.set_path(wp, 2) == gust::Status::kOk);
  REQUIRE(g.update(V(0.5, 0.2, 1)) == gust::Status::kOk);
  const double s = g.progress();
  const V e = g.cross_track_error();
  const double ea = g.along_track_error();
  CHECK(g.update(V(big, big, 1)) == gust::Status::kInvalidArgument);
  CHECK(g.progress() == s);
  CHECK(g.cross_track_error() == e);
  CHECK(g.along_track_error() == ea);
  CHECK(g.reference_at(0.0).p_W.allFinite());
  // Far, but not overflowing: accepted, finite errors.
  CHECK(g.update(V(1e300, 1e300, 1e300)) == gust::Status::kOk);
  CHECK(g.cross_track_error().allFinite());
  CHECK(std::isfinite(g.along_track_error()));
}
