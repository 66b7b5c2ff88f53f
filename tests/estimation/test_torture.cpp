// Torture test of both disturbance filters (issue 4): 10⁶ steps each of mostly realistic but
// often hostile input — NaN, ±Inf, zero, negative, huge and denormal dt; NaN/Inf/huge thrust
// and torques; NaN/Inf/huge and random garbage measurements; random masks; Mahalanobis gating
// switched on and off. After every step: no NaN in the state, the covariance exactly symmetric
// and positive definite, every rejected input reported by the expected status with the state
// and covariance unchanged. Afterwards, 20 s of good data: the estimates return to the truth.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

#include <Eigen/Cholesky>

#include "gust/estimation/disturbance_ekf.hpp"
#include "gust/estimation/disturbance_ukf.hpp"
#include "helpers/chi_square.hpp"
#include "helpers/hover_sim.hpp"
#include "helpers/random.hpp"

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

gust::DisturbanceFilterConfig<double> torture_config() {
  gust::DisturbanceFilterConfig<double> c;
  c.body = gust_test::HoverSim::params();
  return c;
}

// A value that must be rejected: NaN/Inf (kNanInput) or finite but out of domain.
double bad_value(gust_test::Rng& rng, bool* is_nan) {
  const int k = rng.integer(0, 4);
  *is_nan = k <= 2;
  switch (k) {
    case 0: return kNan;
    case 1: return kInf;
    case 2: return -kInf;
    case 3: return 1e12;
    default: return -1e300;
  }
}

struct Tally {
  std::map<gust::Status, long> predict, update;
  long bad_predicts = 0, bad_groups = 0;
};

// The status a group must report for measurement z: the first active component that is
// NaN/Inf gives kNanInput, one outside the accepted domain kInvalidArgument; absent groups kOk.
// The UKF also rejects a partial attitude group (a rotation is all or nothing).
gust::Status expected_vector(const Eigen::Vector3d& v, gust::MeasurementMask bits, double max_abs) {
  for (int i = 0; i < 3; ++i) {
    if (!gust::mask_has(bits, i)) continue;
    if (!std::isfinite(v(i))) return gust::Status::kNanInput;
    if (!(std::abs(v(i)) <= max_abs)) return gust::Status::kInvalidArgument;
  }
  return gust::Status::kOk;
}

template <class Filter>
std::array<gust::Status, 4> expected_statuses(const gust::VehicleMeasurement<double>& z,
                                              const gust::DisturbanceFilterConfig<double>& cfg) {
  using gust::dist_meas::group_bits;
  std::array<gust::Status, 4> e{};
  e[0] = expected_vector(z.p_W, group_bits(z.mask, 0), cfg.max_position);
  e[1] = expected_vector(z.v_W, group_bits(z.mask, 1), cfg.max_velocity);
  const auto ab = group_bits(z.mask, 2);
  e[2] = expected_vector(z.rpy, ab, gust::kMaxEulerAngle<double>);
  if constexpr (Filter::kAttitudeForm == gust::AttitudeForm::kQuaternion) {
    if (e[2] == gust::Status::kOk && ab != 0u && ab != 7u) e[2] = gust::Status::kInvalidArgument;
  }
  e[3] = expected_vector(z.omega_B, group_bits(z.mask, 3), cfg.max_rate);
  return e;
}

template <class Filter>
void set_gates(Filter& f, double gate) {
  f.position_model().gate = gate;
  f.velocity_model().gate = gate;
  f.attitude_model().gate = gate;
  f.rate_model().gate = gate;
}

template <class Filter>
void torture(long steps, unsigned seed, const char* name) {
  const auto t_start = std::chrono::steady_clock::now();
  const auto cfg = torture_config();
  Filter f(cfg);
  gust_test::HoverSim sim(seed);
  sim.substeps = 1;
  gust_test::Rng rng(seed + 1000);
  REQUIRE(f.initialize(sim.measure()) == gust::Status::kOk);
  const double gate3 = gust_test::chi_square_quantile(0.999, 3);
  Tally tally;
  Eigen::LLT<typename Filter::Covariance> llt;
  for (long k = 0; k < steps; ++k) {
    if (k % 5000 == 0) set_gates(f, (k / 5000) % 2 == 0 ? 0.0 : gate3);
    if (k % 20000 == 0) {  // the world changes now and then
      sim.f_ext_W = rng.vec<3>(-2, 2);
      sim.eta_ext_B = rng.vec<3>(-0.05, 0.05);
      sim.p_ref = rng.vec<3>(-3, 3);
    }
    // --- dt ---------------------------------------------------------------------------
    double dt = rng.uniform(0.002, 0.03);
    bool dt_bad = false;
    if (rng.uniform(0, 1) < 0.08) {
      const double choices[] = {0.0, -0.01, -1e300, kNan, kInf, -kInf, 1e3, 1e300, cfg.max_dt * 1.001};
      dt = choices[rng.integer(0, 8)];
      dt_bad = true;
    } else if (rng.uniform(0, 1) < 0.002) {
      dt = 1e-300;  // positive and tiny: valid
    }
    // --- input ---------------------------------------------------------------------------
    gust::DisturbanceInput<double> u = sim.input();
    const double ru = rng.uniform(0, 1);
    if (ru < 0.05) {
      u << rng.uniform(0, 50), rng.vec<3>(-1, 1);  // in-domain garbage
    } else if (ru < 0.12) {
      bool is_nan = false;
      u(rng.integer(0, 3)) = bad_value(rng, &is_nan);
    }
    gust::Status expected_input = gust::Status::kOk;
    if (!u.allFinite()) expected_input = gust::Status::kNanInput;
    else if (!(std::abs(u(0)) <= cfg.force_limit()) || !(u.tail<3>().cwiseAbs().array() <= cfg.torque_limit().array()).all())
      expected_input = gust::Status::kInvalidArgument;
    // --- truth ---------------------------------------------------------------------------
    sim.step(dt_bad || dt < 1e-6 ? 0.01 : dt);
    // --- measurement ---------------------------------------------------------------------
    gust::VehicleMeasurement<double> z = sim.measure();
    const double rz = rng.uniform(0, 1);
    if (rz < 0.08) {  // finite garbage within the accepted domain
      z.p_W = rng.vec<3>(-1e3, 1e3);
      z.v_W = rng.vec<3>(-100, 100);
      z.rpy = rng.vec<3>(-10, 10);
      z.omega_B = rng.vec<3>(-50, 50);
    } else if (rz < 0.18) {  // one bad component
      Eigen::Vector3d* target[4] = {&z.p_W, &z.v_W, &z.rpy, &z.omega_B};
      bool is_nan = false;
      (*target[rng.integer(0, 3)])(rng.integer(0, 2)) = bad_value(rng, &is_nan);
    }
    if (rng.uniform(0, 1) < 0.1) z.mask = static_cast<gust::MeasurementMask>(rng.integer(0, 0xFFF));
    const std::array<gust::Status, 4> expected_group = expected_statuses<Filter>(z, cfg);

    // --- predict ---------------------------------------------------------------------------
    const typename Filter::State x_before = f.state();
    const typename Filter::Covariance P_before = f.covariance();
    const gust::Status sp = f.predict(u, dt);
    ++tally.predict[sp];
    if (dt_bad) {
      REQUIRE(sp == gust::Status::kInvalidDt);
    } else if (expected_input != gust::Status::kOk) {
      REQUIRE(sp == expected_input);
    } else {
      REQUIRE((sp == gust::Status::kOk || sp == gust::Status::kSaturated ||
               sp == gust::Status::kNotPositiveDefinite || sp == gust::Status::kNanDetected));
    }
    if (sp == gust::Status::kInvalidDt || sp == gust::Status::kNanInput || sp == gust::Status::kInvalidArgument ||
        sp == gust::Status::kNanDetected) {
      ++tally.bad_predicts;
      REQUIRE(f.state() == x_before);
      REQUIRE(f.covariance() == P_before);
    }
    // --- update ----------------------------------------------------------------------------
    f.update(z);
    for (int g = 0; g < 4; ++g) {
      const gust::Status sg = f.group_info(g).status;
      ++tally.update[sg];
      const gust::Status e = expected_group[static_cast<std::size_t>(g)];
      if (e != gust::Status::kOk) {
        ++tally.bad_groups;
        INFO(name << " step " << k << " group " << g << " status " << gust::to_string(sg));
        REQUIRE(sg == e);
      } else {
        INFO(name << " step " << k << " group " << g << " status " << gust::to_string(sg));
        REQUIRE((sg == gust::Status::kOk || sg == gust::Status::kSaturated || sg == gust::Status::kGated ||
                 sg == gust::Status::kFallback || sg == gust::Status::kNotPositiveDefinite));
      }
    }
    // --- invariants ----------------------------------------------------------------------
    const auto& x = f.state();
    const auto& P = f.covariance();
    if (!x.allFinite() || !(P == P.transpose()) || llt.compute(P).info() != Eigen::Success ||
        !(P.diagonal().minCoeff() > 0)) {
      INFO(name << " step " << k);
      REQUIRE(x.allFinite());
      REQUIRE(P == P.transpose());
      REQUIRE(llt.info() == Eigen::Success);
      REQUIRE(P.diagonal().minCoeff() > 0);
    }
  }
  // --- good data again: the estimates come back to the truth ---------------------------------
  // A fresh truth (a jump in the data, as after a glitch), gates on, mocap-grade data.
  set_gates(f, gate3);
  sim.substeps = 10;
  sim.p_ref = Eigen::Vector3d(0, 0, 1);
  sim.x = gust::RigidBodyState<double>();
  sim.x.p_W = sim.p_ref;
  sim.f_ext_W = Eigen::Vector3d(0.5, -0.3, 0.8);
  sim.eta_ext_B = Eigen::Vector3d(0.02, -0.01, 0.005);
  double ef = 0, et = 0;
  int n = 0;
  for (int k = 0; k < 3000; ++k) {
    const auto u = sim.input();
    sim.step(0.01);
    const gust::Status s = f.step(u, 0.01, sim.measure());
    REQUIRE(s != gust::Status::kNanInput);
    if (k >= 2000) {
      ef = std::max(ef, (f.force() - sim.f_ext_W).norm());
      et = std::max(et, (f.torque() - sim.eta_ext_B).norm());
      ++n;
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  std::printf("torture %s: %ld steps in %.1f s; predict statuses:", name, steps, seconds);
  for (const auto& kv : tally.predict) std::printf(" %s=%ld", gust::to_string(kv.first), kv.second);
  std::printf("; group statuses:");
  for (const auto& kv : tally.update) std::printf(" %s=%ld", gust::to_string(kv.first), kv.second);
  std::printf("\n  after recovery: max force error %.4f N, max torque error %.5f N m\n", ef, et);
  CHECK(tally.bad_predicts > steps / 20);  // the hostile inputs really were exercised
  CHECK(tally.bad_groups > steps / 20);
  CHECK(tally.update[gust::Status::kGated] > 0);
  // The default tuning follows a torque step within 0.3 s (issue 11), which costs steady-state
  // noise: the bounds are about twice the RMS error of an undisturbed run.
  CHECK(ef < 0.2);
  CHECK(et < 0.015);
}

}  // namespace

// Under AddressSanitizer/UBSan at -O1 (the CI sanitize job) 10⁶ steps of both filters take
// ≈ 6 CPU-minutes (measured: EKF 147 s, UKF 239 s wall on a loaded 2-core machine), so that build
// runs 1.5·10⁵ steps per filter in the default run (≈ 1 min) and the full 10⁶ in the hidden
// [.soak] cases; every other build runs 10⁶ by default.
#if defined(__SANITIZE_ADDRESS__)
constexpr long kDefaultTortureSteps = 150000;
#else
constexpr long kDefaultTortureSteps = 1000000;
#endif

TEST_CASE("torture: disturbance EKF, 1e6 hostile steps", "[estimation][torture]") {
  torture<gust::DisturbanceEkf<double>>(kDefaultTortureSteps, 61, "ekf");
}

TEST_CASE("torture: disturbance UKF, 1e6 hostile steps", "[estimation][torture]") {
  torture<gust::DisturbanceUkf<double>>(kDefaultTortureSteps, 62, "ukf");
}

#if defined(__SANITIZE_ADDRESS__)
TEST_CASE("torture soak: both filters, 1e6 hostile steps under the sanitizers", "[estimation][torture][.soak]") {
  torture<gust::DisturbanceEkf<double>>(1000000, 61, "ekf");
  torture<gust::DisturbanceUkf<double>>(1000000, 62, "ukf");
}
#endif
