// libFuzzer target: path-following guidance, gust::PathGuidance<double> (32 waypoints). The
// bytes choose the configuration (the default, or every field arbitrary) and a sequence of
// set_path (0 … 34 waypoints: clustered, collinear, duplicated, huge, NaN), set_speed, set_yaw,
// reset(progress) and update(position) calls, each followed by reference_at(τ) for several τ.
// Invariants: valid statuses; whenever a path is set (has_path(), which only a set_path that
// returned kOk makes true) every reference — position, velocity, acceleration, tangent, yaw —
// is finite for every finite τ ≥ 0, as are the progress (within [0, length]) and the errors.
// Run: tests/fuzz/run.sh guidance.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fuzz_input.hpp"
#include "gust/control/guidance.hpp"

namespace {

using Guidance = gust::PathGuidance<double>;

Guidance::Config config(gust_fuzz::Input& in) {
  Guidance::Config c;
  if (in.byte() % 4 != 0) return c;  // the default, mostly
  c.speed = in.real(0.5, 0.5);
  c.max_acceleration = in.real(1.0, 1.0);
  c.max_lateral_acceleration = in.real(2.0, 2.0);
  c.corner_radius = in.real(0.0, 1.0);
  c.max_corner_speed_jump = in.real(0.2, 0.2);
  c.min_speed = in.real(0.05, 0.05);
  c.arrival_gain = in.real(1.5, 1.5);
  c.arrival_distance = in.real(0.01, 0.01);
  c.search_window = in.real(1.0, 1.0);
  c.yaw = in.real(0.0, 3.0);
  return c;
}

void check_reference(const Guidance& g, double tau) {
  const gust::PositionReference<double> r = g.reference_at(tau);
  if (!g.has_path()) return;
  GUST_FUZZ_CHECK(r.p_W.allFinite());
  GUST_FUZZ_CHECK(r.v_W.allFinite());
  GUST_FUZZ_CHECK(r.a_W.allFinite());
  GUST_FUZZ_CHECK(r.tangent_W.allFinite());
  GUST_FUZZ_CHECK(std::isfinite(r.yaw) && std::isfinite(r.yaw_rate));
}

void check(const Guidance& g, gust::Status s, gust_fuzz::Input& in) {
  GUST_FUZZ_CHECK(gust_fuzz::valid_status(s));
  GUST_FUZZ_CHECK(static_cast<unsigned>(g.phase()) <= static_cast<unsigned>(gust::GuidancePhase::kHolding));
  if (!g.has_path()) return;
  GUST_FUZZ_CHECK(std::isfinite(g.length()) && g.length() >= 0.0);
  GUST_FUZZ_CHECK(std::isfinite(g.progress()) && g.progress() >= 0.0 && g.progress() <= g.length());
  if (!(g.cross_track_error().allFinite() && std::isfinite(g.along_track_error())))
    std::fprintf(stderr, "status %s, length %g, progress %g, e_cross (%g %g %g), e_along %g\n", gust::to_string(s),
                 g.length(), g.progress(), g.cross_track_error()(0), g.cross_track_error()(1),
                 g.cross_track_error()(2), g.along_track_error());
  GUST_FUZZ_CHECK(g.cross_track_error().allFinite() && std::isfinite(g.along_track_error()));
  check_reference(g, 0.0);
  check_reference(g, 0.1 * in.range(1, 40));
  double tau = std::abs(in.real(1.0, 100.0));
  if (std::isfinite(tau)) check_reference(g, tau);
  check_reference(g, -1.0);  // treated as 0
}

gust::Vec3<double> point(gust_fuzz::Input& in, const gust::Vec3<double>& prev) {
  gust::Vec3<double> p;
  const std::uint8_t sel = in.byte();
  switch (sel % 5) {
    case 0: p = prev; break;  // duplicate
    case 1:                   // within a hair of the previous one
      for (int i = 0; i < 3; ++i) p(i) = prev(i) + in.unit() * 1e-9;
      break;
    case 2:  // collinear continuation
      p = prev + gust::Vec3<double>(in.real(1.0, 1.0), 0.0, 0.0);
      break;
    default:
      for (int i = 0; i < 3; ++i) p(i) = in.real(prev(i), 3.0);
  }
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  gust_fuzz::Input in(data, size);
  Guidance g(config(in));
  gust::Vec3<double> wp[Guidance::kMaxWaypoints + 2];
  int ops = 0;
  while (!in.empty() && ops++ < 40) {
    const std::uint8_t op = in.byte();
    gust::Status s = gust::Status::kOk;
    switch (op % 6) {
      case 0:
      case 1: {
        const int n = in.range(0, Guidance::kMaxWaypoints + 2);
        gust::Vec3<double> prev = gust::Vec3<double>::Zero();
        for (int i = 0; i < n; ++i) prev = wp[i] = point(in, i == 0 ? gust::Vec3<double>::Zero() : prev);
        s = g.set_path(n == 0 && in.flag() ? nullptr : wp, n);
        break;
      }
      case 2: s = g.set_speed(in.real(0.5, 1.0)); break;
      case 3: s = g.set_yaw(in.real(0.0, 3.0)); break;
      case 4: g.reset(in.real(0.0, 5.0)); break;
      default: {
        gust::Vec3<double> p;
        for (int i = 0; i < 3; ++i) p(i) = in.real(0.0, 3.0);
        const int n = in.range(1, 20);  // a few updates walking towards p
        for (int k = 0; k < n; ++k) {
          s = g.update(p);
          if (!(g.cross_track_error().allFinite())) std::fprintf(stderr, "update(%g %g %g)\n", p(0), p(1), p(2));
          check(g, s, in);
          p += 0.05 * g.reference_at(0.0).v_W;
          if (!p.allFinite()) break;
        }
      }
    }
    check(g, s, in);
  }
  return 0;
}
