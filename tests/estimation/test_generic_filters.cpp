// Tests of the generic Ekf<Model> / Ukf<Model> on a linear-Gaussian model (2-D constant
// velocity with a full discrete Q): Monte-Carlo NEES/NIS consistency inside the 95 % χ²
// interval for both filters, agreement of the structured paths with the dense ones
// (sequential scalar vs Joseph update, analytic vs numerical Jacobians, EKF vs UKF), masks,
// gating, resets, and rejection of bad input with the state untouched.
#include <catch2/catch.hpp>

#include "helpers/config_check.hpp"

#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "gust/estimation/ekf.hpp"
#include "gust/estimation/ukf.hpp"
#include "helpers/chi_square.hpp"
#include "helpers/random.hpp"

namespace {

using Vec4 = Eigen::Matrix<double, 4, 1>;
using Mat4 = Eigen::Matrix<double, 4, 4>;
using Vec2 = Eigen::Vector2d;

// x = [px py vx vy], u = [ax ay]; white-noise-acceleration Q (full, correlated).
struct CvModel {
  using Scalar = double;
  static constexpr int kStateDim = 4;
  static constexpr int kInputDim = 2;
  double q = 0.5;  // acceleration noise density [m²/s³]

  static Mat4 F(double dt) {
    Mat4 F = Mat4::Identity();
    F(0, 2) = F(1, 3) = dt;
    return F;
  }
  Vec4 transition(const Vec4& x, const Vec2& u, double dt) const {
    Vec4 xn = F(dt) * x;
    xn.head<2>() += 0.5 * dt * dt * u;
    xn.tail<2>() += dt * u;
    return xn;
  }
  void process_noise(const Vec4&, const Vec2&, double dt, Mat4& Q) const {
    Q.setZero();
    Q(0, 0) = Q(1, 1) = q * dt * dt * dt / 3;
    Q(0, 2) = Q(2, 0) = Q(1, 3) = Q(3, 1) = q * dt * dt / 2;
    Q(2, 2) = Q(3, 3) = q * dt;
  }
  void transition_jacobian(const Vec4&, const Vec2&, double dt, Mat4& J) const { J = F(dt); }
};

// The same model without an analytic Jacobian: the EKF falls back to central differences.
struct CvModelNumeric {
  using Scalar = double;
  static constexpr int kStateDim = 4;
  static constexpr int kInputDim = 2;
  CvModel m;
  Vec4 transition(const Vec4& x, const Vec2& u, double dt) const { return m.transition(x, u, dt); }
  void process_noise(const Vec4& x, const Vec2& u, double dt, Mat4& Q) const { m.process_noise(x, u, dt, Q); }
};

// Position measured directly: a selection with diagonal R (sequential scalar updates).
struct PosMeas {
  static constexpr int kDim = 2;
  static constexpr std::array<int, 2> kSelection{{0, 1}};
  Vec2 r = Vec2(0.04, 0.09);
  double gate = 0;
  Vec2 innovation(const Vec4& x, const Vec2& z) const { return z - x.head<2>(); }
  Vec2 noise_variance() const { return r; }
  double gate_threshold() const { return gate; }
};

// The same measurement declared without its structure: the dense Joseph / UT update.
struct PosMeasDense {
  static constexpr int kDim = 2;
  Vec2 r = Vec2(0.04, 0.09);
  double gate = 0;
  Vec2 innovation(const Vec4& x, const Vec2& z) const { return z - x.head<2>(); }
  Eigen::Matrix2d noise_covariance() const { return r.asDiagonal(); }
  double gate_threshold() const { return gate; }
};

// A dense linear measurement mixing position and velocity, correlated R, analytic H.
struct MixedMeas {
  static constexpr int kDim = 2;
  static Eigen::Matrix<double, 2, 4> H() {
    Eigen::Matrix<double, 2, 4> h;
    h << 1, 0, 0.5, 0, 0.3, 1, 0, 0.2;
    return h;
  }
  Vec2 innovation(const Vec4& x, const Vec2& z) const { return z - H() * x; }
  Eigen::Matrix2d noise_covariance() const {
    Eigen::Matrix2d R;
    R << 0.05, 0.01, 0.01, 0.08;
    return R;
  }
  void jacobian(const Vec4&, Eigen::Matrix<double, 2, 4>& J) const { J = H(); }
};

Mat4 initial_cov() {
  Vec4 d(1.0, 1.0, 0.25, 0.25);
  return d.asDiagonal();
}

template <class Filter>
Filter make_filter() {
  typename Filter::Config c;
  c.max_dt = 1.0;
  return Filter(typename Filter::ModelType(), c);
}

// Draws from N(0, S).
template <int N>
Eigen::Matrix<double, N, 1> sample(gust_test::Rng& rng, const Eigen::Matrix<double, N, N>& S) {
  const Eigen::Matrix<double, N, N> L = S.llt().matrixL();
  return L * rng.gaussian<N>();
}

struct Consistency {
  double nees_mid = 0, nees_end = 0, nis_mean = 0;
};

// M runs of K steps with truth drawn from the model itself; NEES averaged over runs at two
// times, NIS averaged over runs and time.
template <class Filter, class Meas>
Consistency monte_carlo(int runs, int steps, unsigned seed) {
  gust_test::Rng rng(seed);
  const CvModel truth_model;
  const Meas meas;
  const Mat4 P0 = initial_cov();
  const double dt = 0.1;
  Consistency c;
  for (int r = 0; r < runs; ++r) {
    Filter f = make_filter<Filter>();
    Vec4 x_true(0, 0, 1, -0.5);
    const Vec4 x0 = x_true + sample<4>(rng, P0);
    REQUIRE(f.initialize(x0, P0) == gust::Status::kOk);
    for (int k = 1; k <= steps; ++k) {
      const Vec2 u(std::sin(0.1 * k), std::cos(0.07 * k));
      Mat4 Q;
      truth_model.process_noise(x_true, u, dt, Q);
      x_true = truth_model.transition(x_true, u, dt) + sample<4>(rng, Q);
      REQUIRE(f.predict(u, dt) == gust::Status::kOk);
      Eigen::Matrix2d R = gust::MeasurementTraits<Meas, CvModel>::noise_covariance(meas);
      Vec2 z;
      if constexpr (std::is_same_v<Meas, MixedMeas>) z = MixedMeas::H() * x_true + sample<2>(rng, R);
      else z = x_true.head<2>() + sample<2>(rng, R);
      REQUIRE(f.update(meas, z) == gust::Status::kOk);
      c.nis_mean += f.last_update().nis;
      const Vec4 e = x_true - f.state();
      const double nees = e.dot(f.covariance().ldlt().solve(e));
      if (k == steps / 2) c.nees_mid += nees;
      if (k == steps) c.nees_end += nees;
    }
  }
  c.nees_mid /= runs;
  c.nees_end /= runs;
  c.nis_mean /= static_cast<double>(runs) * steps;
  return c;
}

void check_consistency(const Consistency& c, int runs, int steps) {
  using gust_test::chi_square_quantile;
  const double lo = chi_square_quantile(0.025, 4.0 * runs) / runs;
  const double hi = chi_square_quantile(0.975, 4.0 * runs) / runs;
  INFO("NEES mid " << c.nees_mid << ", end " << c.nees_end << ", 95% interval [" << lo << ", " << hi << "]");
  CHECK(c.nees_mid > lo);
  CHECK(c.nees_mid < hi);
  CHECK(c.nees_end > lo);
  CHECK(c.nees_end < hi);
  // NIS: M·K samples of χ²(2), white for an optimal filter, so the mean is χ²(2 M K)/(M K).
  // This tight extra check (±2.6 % at these sizes) is made at 99 %.
  const double n = static_cast<double>(runs) * steps;
  const double nlo = chi_square_quantile(0.005, 2.0 * n) / n;
  const double nhi = chi_square_quantile(0.995, 2.0 * n) / n;
  INFO("NIS mean " << c.nis_mean << ", 99% interval [" << nlo << ", " << nhi << "]");
  CHECK(c.nis_mean > nlo);
  CHECK(c.nis_mean < nhi);
}

}  // namespace

TEST_CASE("chi-square quantiles match tabulated values", "[estimation][helpers]") {
  // Reference values (regularised incomplete gamma, bisection): χ²_{0.975}(10) = 20.4832,
  // χ²_{0.025}(100) = 74.2219, χ²_{0.025}(400) = 346.4818, χ²_{0.975}(400) = 457.3055.
  CHECK(gust_test::chi_square_quantile(0.975, 10) == Approx(20.4832).epsilon(0.005));
  CHECK(gust_test::chi_square_quantile(0.025, 100) == Approx(74.2219).epsilon(0.001));
  CHECK(gust_test::chi_square_quantile(0.025, 400) == Approx(346.4818).epsilon(0.0005));
  CHECK(gust_test::chi_square_quantile(0.975, 400) == Approx(457.3055).epsilon(0.0005));
}

TEST_CASE("EKF on a linear-Gaussian model is consistent (NEES, NIS)", "[estimation][ekf][nees]") {
  const int runs = 100, steps = 60;
  SECTION("sequential scalar updates") {
    check_consistency(monte_carlo<gust::Ekf<CvModel>, PosMeas>(runs, steps, 101), runs, steps);
  }
  SECTION("dense Joseph update, correlated R, mixed measurement") {
    check_consistency(monte_carlo<gust::Ekf<CvModel>, MixedMeas>(runs, steps, 102), runs, steps);
  }
}

TEST_CASE("UKF on a linear-Gaussian model is consistent (NEES, NIS)", "[estimation][ukf][nees]") {
  const int runs = 100, steps = 60;
  SECTION("sequential scalar updates") {
    check_consistency(monte_carlo<gust::Ukf<CvModel>, PosMeas>(runs, steps, 201), runs, steps);
  }
  SECTION("unscented update") {
    check_consistency(monte_carlo<gust::Ukf<CvModel>, MixedMeas>(runs, steps, 202), runs, steps);
  }
}

TEST_CASE("an over-confident filter fails the NEES test", "[estimation][nees]") {
  // The consistency check must be able to fail: a filter that believes the process is
  // 20 times quieter than it is produces NEES far above the interval.
  gust_test::Rng rng(303);
  const CvModel truth;
  const int runs = 100, steps = 60;
  double nees = 0;
  for (int r = 0; r < runs; ++r) {
    CvModel wrong;
    wrong.q = truth.q / 20;
    gust::Ekf<CvModel> f(wrong);
    Vec4 x(0, 0, 1, 0);
    REQUIRE(f.initialize(x, initial_cov()) == gust::Status::kOk);
    for (int k = 0; k < steps; ++k) {
      Mat4 Q;
      truth.process_noise(x, Vec2::Zero(), 0.1, Q);
      x = truth.transition(x, Vec2::Zero(), 0.1) + sample<4>(rng, Q);
      f.predict(Vec2::Zero(), 0.1);
      f.update(PosMeas{}, Vec2(x.head<2>() + sample<2>(rng, Eigen::Vector2d(0.04, 0.09).asDiagonal().toDenseMatrix())));
    }
    const Vec4 e = x - f.state();
    nees += e.dot(f.covariance().ldlt().solve(e));
  }
  CHECK(nees / runs > gust_test::chi_square_quantile(0.975, 4.0 * runs) / runs * 1.5);
}

TEST_CASE("structured and dense paths of the generic filters agree", "[estimation][structure]") {
  gust_test::Rng rng(7);
  const Vec4 x0(0.3, -0.2, 1.0, 0.4);
  Mat4 P0 = rng.spd<4>(0.05, 2.0);
  const Vec2 u(0.2, -0.1);
  const Vec2 z(0.5, -0.4);

  SECTION("sequential scalar update == Joseph-form dense update") {
    gust::Ekf<CvModel> a, b;
    REQUIRE(a.initialize(x0, P0) == gust::Status::kOk);
    REQUIRE(b.initialize(x0, P0) == gust::Status::kOk);
    REQUIRE(a.update(PosMeas{}, z) == gust::Status::kOk);
    REQUIRE(b.update(PosMeasDense{}, z) == gust::Status::kOk);
    CHECK((a.state() - b.state()).cwiseAbs().maxCoeff() < 1e-12);
    CHECK((a.covariance() - b.covariance()).cwiseAbs().maxCoeff() < 1e-12);
    CHECK(a.last_update().nis == Approx(b.last_update().nis).epsilon(1e-10));
    CHECK(a.covariance() == a.covariance().transpose());  // exactly symmetric
  }
  SECTION("masked sequential update == masked dense update, masked component ignored") {
    gust::Ekf<CvModel> a, b;
    a.initialize(x0, P0);
    b.initialize(x0, P0);
    const Vec2 zn(0.5, std::numeric_limits<double>::quiet_NaN());
    REQUIRE(a.update(PosMeas{}, zn, 0x1u) == gust::Status::kOk);
    REQUIRE(b.update(PosMeasDense{}, zn, 0x1u) == gust::Status::kOk);
    CHECK(a.last_update().dof == 1);
    CHECK((a.state() - b.state()).cwiseAbs().maxCoeff() < 1e-12);
    CHECK((a.covariance() - b.covariance()).cwiseAbs().maxCoeff() < 1e-12);
  }
  SECTION("unscented update of a linear measurement == Kalman update") {
    gust::Ukf<CvModel> a;
    gust::Ekf<CvModel> b;
    a.initialize(x0, P0);
    b.initialize(x0, P0);
    REQUIRE(a.update(MixedMeas{}, z) == gust::Status::kOk);
    REQUIRE(b.update(MixedMeas{}, z) == gust::Status::kOk);
    CHECK((a.state() - b.state()).cwiseAbs().maxCoeff() < 1e-10);
    CHECK((a.covariance() - b.covariance()).cwiseAbs().maxCoeff() < 1e-10);
  }
  SECTION("UKF prediction of a linear model == EKF prediction") {
    gust::Ukf<CvModel> a;
    gust::Ekf<CvModel> b;
    a.initialize(x0, P0);
    b.initialize(x0, P0);
    REQUIRE(a.predict(u, 0.1) == gust::Status::kOk);
    REQUIRE(b.predict(u, 0.1) == gust::Status::kOk);
    CHECK((a.state() - b.state()).cwiseAbs().maxCoeff() < 1e-12);
    CHECK((a.covariance() - b.covariance()).cwiseAbs().maxCoeff() < 1e-12);
  }
  SECTION("numerical Jacobian fallback == analytic Jacobian") {
    gust::Ekf<CvModel> a;
    gust::Ekf<CvModelNumeric> b;
    a.initialize(x0, P0);
    b.initialize(x0, P0);
    REQUIRE(a.predict(u, 0.1) == gust::Status::kOk);
    REQUIRE(b.predict(u, 0.1) == gust::Status::kOk);
    CHECK((a.state() - b.state()).cwiseAbs().maxCoeff() < 1e-12);
    CHECK((a.covariance() - b.covariance()).cwiseAbs().maxCoeff() < 1e-8);
  }
}

TEST_CASE("generic filters reject bad input and leave the state untouched", "[estimation][robust]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  gust::Ekf<CvModel> ekf;
  gust::Ukf<CvModel> ukf;
  CHECK(ekf.predict(Vec2::Zero(), 0.1) == gust::Status::kNotInitialized);
  CHECK(ukf.update(PosMeas{}, Vec2::Zero()) == gust::Status::kNotInitialized);
  CHECK(ekf.initialize(Vec4::Constant(nan), initial_cov()) == gust::Status::kNanInput);
  Mat4 not_pd = initial_cov();
  not_pd(0, 0) = -1;
  CHECK(ekf.initialize(Vec4::Zero(), not_pd) == gust::Status::kNotPositiveDefinite);
  CHECK_FALSE(ekf.initialized());
  REQUIRE(ekf.initialize(Vec4(1, 2, 3, 4), initial_cov()) == gust::Status::kOk);
  REQUIRE(ukf.initialize(Vec4(1, 2, 3, 4), initial_cov()) == gust::Status::kOk);
  const Vec4 x = ekf.state();
  const Mat4 P = ekf.covariance();
  for (double dt : {0.0, -0.01, nan, inf, -inf, 2.0, 1e300}) {
    CHECK(ekf.predict(Vec2::Zero(), dt) == gust::Status::kInvalidDt);
    CHECK(ukf.predict(Vec2::Zero(), dt) == gust::Status::kInvalidDt);
  }
  CHECK(ekf.predict(Vec2(nan, 0), 0.1) == gust::Status::kNanInput);
  CHECK(ukf.predict(Vec2(0, inf), 0.1) == gust::Status::kNanInput);
  CHECK(ekf.update(PosMeas{}, Vec2(nan, 0)) == gust::Status::kNanInput);
  CHECK(ekf.update(MixedMeas{}, Vec2(0, inf)) == gust::Status::kNanInput);
  CHECK(ukf.update(MixedMeas{}, Vec2(nan, 0)) == gust::Status::kNanInput);
  PosMeas bad_r;
  bad_r.r = Vec2(-1, 1);
  CHECK(ekf.update(bad_r, Vec2(0, 0)) == gust::Status::kInvalidArgument);
  CHECK(ekf.state() == x);
  CHECK(ekf.covariance() == P);
  CHECK(ukf.state() == x);
  CHECK(ukf.covariance() == P);
  // A masked-out NaN is not an error, and an empty mask is a no-op.
  CHECK(ekf.update(PosMeas{}, Vec2(1, nan), 0x1u) == gust::Status::kOk);
  CHECK(ekf.update(PosMeas{}, Vec2(nan, nan), 0x0u) == gust::Status::kOk);
  ekf.reset();
  CHECK_FALSE(ekf.initialized());
  CHECK(ekf.update(PosMeas{}, Vec2(1, 1)) == gust::Status::kNotInitialized);
}

TEST_CASE("Mahalanobis gate rejects outliers, reset_to_measurement recovers", "[estimation][gate]") {
  gust::Ekf<CvModel> ekf;
  REQUIRE(ekf.initialize(Vec4::Zero(), initial_cov()) == gust::Status::kOk);
  PosMeas m;
  m.gate = gust_test::chi_square_quantile(0.999, 2);
  const Mat4 P = ekf.covariance();
  // S = P_pp + R = diag(1.04, 1.09): an innovation of 10 m is ~90 in NIS.
  CHECK(ekf.update(m, Vec2(10, 0)) == gust::Status::kGated);
  CHECK(ekf.last_update().gated);
  CHECK(ekf.last_update().nis == Approx(100 / 1.04).epsilon(1e-9));
  CHECK(ekf.state() == Vec4::Zero());
  CHECK(ekf.covariance() == P);
  CHECK(ekf.update(m, Vec2(1, 0.5)) == gust::Status::kOk);
  CHECK_FALSE(ekf.last_update().gated);
  // Dense path gates the same way.
  PosMeasDense md;
  md.gate = m.gate;
  CHECK(ekf.update(md, Vec2(-20, 5)) == gust::Status::kGated);
  // Reset: the selected states jump to the measurement, decorrelated, variance R.
  REQUIRE(ekf.reset_to_measurement(m, Vec2(10, -3)) == gust::Status::kOk);
  CHECK(ekf.state()(0) == 10);
  CHECK(ekf.state()(1) == -3);
  CHECK(ekf.covariance()(0, 0) == m.r(0));
  CHECK(ekf.covariance()(0, 2) == 0);
  CHECK(gust::positive_definite(ekf.covariance()));
  CHECK(ekf.update(m, Vec2(10.1, -3)) == gust::Status::kOk);
}

TEST_CASE("filter and sigma-point configurations are validated", "[estimation][config]") {
  gust::UkfConfig<double, 4> c;
  CHECK(c.validate().ok());
  c.alpha = 0;
  CHECK_FALSE(c.validate().ok());
  gust_test::check_unconfigured(gust::Ukf<CvModel>(CvModel{}, c), "alpha");
  c.alpha = 1;
  c.kappa = -5;  // N + κ < 0
  CHECK(c.validate().message().find("kappa") != std::string::npos);
  c.kappa = 0;
  c.beta = -1;
  CHECK(c.validate().message().find("beta") != std::string::npos);
  gust::FilterConfig<double, 4> f;
  f.max_dt = -1;
  CHECK(f.validate().message().find("max_dt") != std::string::npos);
  f.max_dt = 1;
  f.variance_floor(2) = 2;
  f.variance_cap(2) = 1;
  CHECK_FALSE(f.validate().ok());
  gust_test::check_unconfigured(gust::Ekf<CvModel>(CvModel{}, f), "variance_floor");

  // Weights: Σ w_m = 1, and the scaled transform reproduces the covariance of a linear map.
  const auto w = gust::SigmaWeights<double>::compute(4, 0.5, 2.0, 1.0);
  CHECK(w.mean0 + 8 * w.other == Approx(1.0));
  CHECK(w.gamma * w.gamma * 2 * w.other == Approx(1.0));
}

TEST_CASE("variance caps and floors are applied", "[estimation][health]") {
  gust::Ekf<CvModel>::Config c;
  c.variance_cap = Vec4(2, 2, 0.5, 0.5);
  c.variance_floor = Vec4::Constant(0.03);
  gust::Ekf<CvModel> ekf(CvModel{}, c);
  REQUIRE(ekf.initialize(Vec4::Zero(), initial_cov()) == gust::Status::kOk);
  for (int k = 0; k < 200; ++k) REQUIRE(ekf.predict(Vec2::Zero(), 0.5) == gust::Status::kOk);
  for (int i = 0; i < 4; ++i) CHECK(ekf.covariance()(i, i) <= c.variance_cap(i) * (1 + 1e-12));
  CHECK(gust::positive_definite(ekf.covariance()));
  PosMeas m;
  m.r = Vec2(1e-8, 1e-8);
  for (int k = 0; k < 5; ++k) REQUIRE(ekf.update(m, Vec2(0, 0)) == gust::Status::kOk);
  CHECK(ekf.covariance()(0, 0) >= 0.03);
  CHECK(ekf.covariance()(1, 1) >= 0.03);
}
