// Tests of gust/core: status names, named index slices, validation messages, assert handler.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <utility>
#include <stdexcept>
#include <string>

#include "gust/core/assert.hpp"
#include "gust/core/exceptions.hpp"
#include "gust/core/index.hpp"
#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"

namespace {
namespace idx {
inline constexpr gust::Slice<0, 3> pos{};
inline constexpr gust::Slice<3, 3> vel{};
inline constexpr gust::Slice<6, 2> extra{};
}  // namespace idx
static_assert(gust::tiles<8>(idx::pos, idx::vel, idx::extra), "layout must tile");
static_assert(!gust::tiles<9>(idx::pos, idx::vel, idx::extra), "a gap must be detected");
static_assert(!gust::tiles<8>(idx::vel, idx::pos, idx::extra), "order must be checked");

struct Cfg {
  double mass = 1.0;
  Eigen::Vector3d inertia = Eigen::Vector3d::Ones();
  gust::Validation validate() const {
    gust::Validation v("vehicle");
    v.positive("mass", mass).all_positive("inertia", inertia);
    return v;
  }
};

int g_handler_calls = 0;
void counting_handler(const char*, const char*, const char*, int) { ++g_handler_calls; }
}  // namespace

TEST_CASE("status names are unique and non-empty", "[core]") {
  using gust::Status;
  const Status all[] = {Status::kOk,          Status::kSaturated,      Status::kNanInput,
                        Status::kInvalidDt,   Status::kInvalidArgument, Status::kNotPositiveDefinite,
                        Status::kGated,       Status::kNotInitialized, Status::kNanDetected,
                        Status::kMaxIter,     Status::kMinStep,        Status::kQpFailure,
                        Status::kInfeasible,  Status::kFallback};
  for (auto a : all) {
    REQUIRE(std::strlen(gust::to_string(a)) > 0);
    REQUIRE(std::string(gust::to_string(a)) != "unknown");
    for (auto b : all)
      if (a != b) REQUIRE(std::string(gust::to_string(a)) != gust::to_string(b));
  }
  REQUIRE(gust::is_ok(Status::kOk));
  REQUIRE(gust::is_ok(Status::kSaturated));
  REQUIRE_FALSE(gust::is_ok(Status::kNanInput));
  REQUIRE(gust::worst(Status::kOk, Status::kNanInput) == Status::kNanInput);
  REQUIRE(gust::worst(Status::kQpFailure, Status::kSaturated) == Status::kQpFailure);
}

TEST_CASE("named slices give fixed-size views", "[core]") {
  Eigen::Matrix<double, 8, 1> x;
  x << 0, 1, 2, 3, 4, 5, 6, 7;
  auto v = gust::seg(x, idx::vel);
  STATIC_REQUIRE(decltype(v)::RowsAtCompileTime == 3);
  REQUIRE(v(0) == 3.0);
  gust::seg(x, idx::extra).setConstant(-1.0);
  REQUIRE(x(6) == -1.0);
  REQUIRE(x(7) == -1.0);

  Eigen::Matrix<double, 8, 8> P = Eigen::Matrix<double, 8, 8>::Zero();
  gust::blk(P, idx::vel, idx::pos).setIdentity();
  REQUIRE(P(3, 0) == 1.0);
  REQUIRE(P(5, 2) == 1.0);
  REQUIRE(P.sum() == 3.0);
  const auto& Pc = P;
  REQUIRE(gust::blk(Pc, idx::vel, idx::pos).trace() == 3.0);
}

TEST_CASE("validation names the first bad field", "[core]") {
  Cfg c;
  REQUIRE(c.validate().ok());
  c.mass = -2.0;
  c.inertia(1) = 0.0;
  const auto v = c.validate();
  REQUIRE_FALSE(v.ok());
  REQUIRE(v.message() == "vehicle.mass must be > 0 (got -2)");
  c.mass = 1.0;
  REQUIRE(c.validate().message() == "vehicle.inertia[1] must be > 0 (got 0)");
  REQUIRE_THROWS_AS(gust::validated(c), std::invalid_argument);
  try {
    gust::validated(c);
  } catch (const std::invalid_argument& e) {
    REQUIRE(std::string(e.what()).find("inertia[1]") != std::string::npos);
  }

  gust::Validation outer("mpc");
  outer.merge(c.validate());
  REQUIRE(outer.message() == "mpc.vehicle.inertia[1] must be > 0 (got 0)");

  gust::Validation r;
  r.in_range("u", 1.5, 0.0, 1.0);
  REQUIRE(r.message() == "u must be in [0, 1] (got 1.5)");
  gust::Validation l;
  l.less("t_min", 2.0, "t_max", 1.0);
  REQUIRE(l.message() == "t_min must be < t_max (got 2 >= 1)");
  gust::Validation n;
  n.finite("x", std::numeric_limits<double>::quiet_NaN());
  REQUIRE_FALSE(n.ok());
  gust::Validation q;
  q.require(false, "mode", "must be one of {rti, sqp}");
  REQUIRE(q.message() == "mode must be one of {rti, sqp}");
}

TEST_CASE("assert handler is replaceable", "[core]") {
  // Tests are built with GUST_ENABLE_ASSERTS; catch_main.cpp installs a handler that aborts.
  const auto before = gust::assert_failure_count();
  auto previous = gust::set_assert_handler(&counting_handler);
  GUST_ASSERT(1 + 1 == 3, "routed to the custom handler");
  GUST_ASSERT(true, "not triggered");
  REQUIRE(g_handler_calls == 1);
  REQUIRE(gust::assert_failure_count() == before + 1);
  gust::set_assert_handler(nullptr);  // the default handler only counts
  GUST_ASSERT(false, "counted, never aborts");
  REQUIRE(gust::assert_failure_count() == before + 2);
  gust::set_assert_handler(previous);
}

TEST_CASE("finite checks", "[core]") {
  Eigen::Vector3d a(1, 2, 3);
  REQUIRE(gust::all_finite(a));
  a(1) = std::numeric_limits<double>::infinity();
  REQUIRE_FALSE(gust::all_finite(a));
  a(1) = std::numeric_limits<double>::quiet_NaN();
  REQUIRE_FALSE(gust::all_finite(a));
  REQUIRE(gust::clamp(5.0, 0.0, 1.0) == 1.0);
  REQUIRE(gust::gravity_W<float>().z() == Approx(-9.81f));
}

// normalize_in_place, normalized and divided exist because Eigen's float packet division is a
// 16-bit reciprocal estimate on 32-bit ARM NEON (types.hpp): there, Eigen's own normalize()
// leaves a float quaternion off-unit by up to 1.5e-5. This case fails on such a target when
// they fall back to it, and holds everywhere at float's rounding (tests/qemu/run.sh runs it).
TEMPLATE_TEST_CASE("normalisation and vector division are exact to rounding on every target", "[core]", float,
                   double) {
  using T = TestType;
  const double eps = std::numeric_limits<T>::epsilon();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0), e(-6.0, 6.0);
  double worst_norm = 0, worst_div = 0;
  for (int i = 0; i < 2000; ++i) {
    const double scale = std::pow(10.0, e(rng));
    const Eigen::Vector4d vd(u(rng) * scale, u(rng) * scale, u(rng) * scale, u(rng) * scale);
    gust::Quat<T> q(vd.cast<T>()(3), vd.cast<T>()(0), vd.cast<T>()(1), vd.cast<T>()(2));
    gust::normalize_in_place(q);
    worst_norm = std::max(worst_norm, std::abs(q.coeffs().template cast<double>().norm() - 1.0));
    const gust::Vec3<T> n = gust::normalized(gust::Vec3<T>(vd.head<3>().cast<T>()));
    worst_norm = std::max(worst_norm, std::abs(n.template cast<double>().norm() - 1.0));
    const T s = static_cast<T>(0.5 + std::abs(u(rng)) * scale);
    const gust::Vec4<T> v = vd.cast<T>();
    const gust::Vec4<T> d = gust::divided(v, s);
    for (int k = 0; k < 4; ++k) {
      const double exact = static_cast<double>(v(k)) / static_cast<double>(s);
      if (exact != 0.0) worst_div = std::max(worst_div, std::abs(static_cast<double>(d(k)) / exact - 1.0));
    }
  }
  INFO("worst |norm - 1| " << worst_norm << ", worst relative quotient error " << worst_div << " (eps " << eps << ")");
  CHECK(worst_norm <= 4 * eps);
  CHECK(worst_div <= 2 * eps);
  // A zero vector is left as it is (as Eigen's normalize() leaves it), not turned into NaN.
  gust::Vec3<T> z = gust::Vec3<T>::Zero();
  gust::normalize_in_place(z);
  CHECK(z.isZero(0));
}

TEST_CASE("validation messages format numbers like printf %g without a heap", "[core]") {
  const auto msg = [](double v) {
    gust::Validation y;
    y.positive("v", -v);
    char buf[64];
    std::snprintf(buf, sizeof(buf), "v must be > 0 (got %g)", -v);
    return std::make_pair(std::string(y.message()), std::string(buf));
  };
  for (double v : {1.0, 2.5, 1e-300, 3.14159265, 123456.0, 999999.5, 1234567.0, 1e-5, 0.0001, 1e200,
                   4.9e-324, 1.7976931348623157e308, 0.1, 100.0, 1e5, 999.9999}) {
    const auto m = msg(v);
    INFO("v = " << v);
    CHECK(m.first == m.second);
  }
  // Random values over the whole double range, log-uniform: the formatting scales by exact
  // powers of ten (no libm pow/log10), and must agree with printf everywhere but within an ulp
  // of a decimal tie, which random values do not hit.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> exponent(-323.0, 308.0);
  int differ = 0;
  std::string first_difference;
  for (int i = 0; i < 20000; ++i) {
    const auto m = msg(std::pow(10.0, exponent(rng)));
    if (m.first != m.second && differ++ == 0) first_difference = m.first + " vs printf " + m.second;
  }
  INFO(first_difference);
  CHECK(differ == 0);
  gust::Validation inf;
  inf.finite("x", std::numeric_limits<double>::infinity());
  CHECK(inf.message() == "x must be finite (got inf)");
  gust::Validation nan;
  nan.positive("x", std::numeric_limits<double>::quiet_NaN());
  CHECK(nan.message() == "x must be > 0 (got nan)");
  // A message longer than the buffer is truncated, never overflows, and is still a failure.
  gust::Validation longv(std::string(200, 'p'));
  longv.require(false, std::string(300, 'f'), "must be short");
  CHECK_FALSE(longv.ok());
  CHECK(longv.message().size() < gust::Validation::kCapacity);
  CHECK(std::strlen(longv.c_str()) == longv.message().size());
  // A failure with an empty field name and reason is still a failure.
  gust::Validation empty;
  empty.require(false, "", "");
  CHECK_FALSE(empty.ok());
}

TEST_CASE("worst() ranks statuses by severity", "[core]") {
  using gust::Status;
  // Issue 15: kFallback used to outrank kNanDetected because worst() compared declaration
  // order; a warning must never hide a failure.
  CHECK(gust::worst(Status::kFallback, Status::kNanDetected) == Status::kNanDetected);
  CHECK(gust::worst(Status::kNanDetected, Status::kFallback) == Status::kNanDetected);
  CHECK(gust::worst(Status::kGated, Status::kNotPositiveDefinite) == Status::kNotPositiveDefinite);
  CHECK(gust::worst(Status::kSaturated, Status::kOk) == Status::kSaturated);
  CHECK(gust::worst(Status::kMaxIter, Status::kQpFailure) == Status::kQpFailure);
  CHECK(gust::worst(Status::kInvalidConfig, Status::kNanDetected) == Status::kInvalidConfig);
  const Status order[] = {Status::kOk,          Status::kSaturated,      Status::kGated,
                          Status::kMaxIter,     Status::kMinStep,        Status::kFallback,
                          Status::kInvalidDt,   Status::kNanInput,       Status::kInvalidArgument,
                          Status::kNotInitialized, Status::kInfeasible,  Status::kQpFailure,
                          Status::kNotPositiveDefinite, Status::kNanDetected, Status::kInvalidConfig};
  for (std::size_t i = 1; i < sizeof(order) / sizeof(order[0]); ++i) {
    CHECK(gust::severity(order[i - 1]) < gust::severity(order[i]));
    CHECK(std::string(gust::to_string(order[i])) != "unknown");
  }
}
