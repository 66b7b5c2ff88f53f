// Issue 14's ULog round trip: a gust::sim weight-drop run logged as PX4 would log it
// (tests/helpers/px4_sim_log.hpp: PX4 topics, NED/FRD, float32, topics at different rates, two
// battery instances, a dropout), read back by gust's ULog reader, converted by
// gust/io/px4_ulog.hpp and replayed by gust/io/replay.hpp (what gust_replay runs). The estimate
// matches the same run fed directly to the front end to within 1e-9 (EKF here; the UKF in
// gust_replay's CTest cases), for the current and the older topic names, and for the log with
// its tail cut off.
// The hidden case "[.replay_files]" writes the logs gust_replay's CTest cases read.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <memory>
#include <random>
#include <cstdio>
#include <string>
#include <vector>

#include "gust/control/pid.hpp"
#include "gust/estimation/disturbance_ekf.hpp"
#include "gust/estimation/disturbance_estimator.hpp"
#include "gust/estimation/disturbance_ukf.hpp"
#include "gust/estimation/tuning.hpp"
#include "gust/io/px4_ulog.hpp"
#include "gust/io/replay.hpp"
#include "gust/io/ulog_reader.hpp"
#include "gust/sim/scenarios.hpp"
#include "helpers/px4_sim_log.hpp"

namespace {

using ReplayEkf = gust::DisturbanceEstimator<gust::DisturbanceEkf<double>, 4>;
// The UKF's replay is compared in gust_replay's CTest case ulog_ukf_matches_direct (against the
// directly fed run written below), where its replay is compiled anyway: instantiating it here
// too would cost the sanitizer build a quarter minute.
using ReplayUkf = gust::DisturbanceEstimator<gust::DisturbanceUkf<double>, 4>;

// A scenario flown by the default PID, recorded at every estimator call.
std::vector<gust_test::SimSample> record_flight(const gust::sim::Scenario<4>& scenario) {
  gust::PidPositionController<double> pid;
  gust_test::SimRecorder rec;
  gust::sim::RunOptions opt;
  opt.keep_trace = false;
  gust::sim::run_scenario<4>(scenario, pid, &rec, opt);
  return rec.samples;
}

// A weight drop at half time of a hover, mocap grade.
std::vector<gust_test::SimSample> record_weight_drop(double duration) {
  return record_flight(gust::sim::weight_drop_scenario(gust::sim::StateSensorParams::mocap(), duration / 2, duration));
}

// An external force that is a random walk of known density [N/√s] per world axis.
class ReplayRandomWalkForce final : public gust::sim::Disturbance {
 public:
  explicit ReplayRandomWalkForce(double density) : density_(density) {}
  const char* name() const noexcept override { return "random_walk_force"; }
  void apply(const gust::sim::DisturbanceContext&, Eigen::Vector3d& f_W, Eigen::Vector3d&) const override { f_W += f_; }
  void advance(double, double dt) override {
    for (int i = 0; i < 3; ++i) f_(i) += density_ * std::sqrt(dt) * nd_(gen_);
  }
  void reset(std::uint64_t seed) override {
    gen_.seed(static_cast<unsigned>(seed) + 99u);
    f_.setZero();
  }

 private:
  double density_;
  Eigen::Vector3d f_ = Eigen::Vector3d::Zero();
  std::mt19937 gen_{1};
  std::normal_distribution<double> nd_{0.0, 1.0};
};

// gust_tune's check: a hover with a random-walk force of 0.3 m/s²/√s (× the mass) and a state
// estimator without delay or drift, to which Px4SimLog adds white noise of known σ.
std::vector<gust_test::SimSample> record_random_walk(double duration) {
  auto scenario = gust::sim::hover_scenario(duration, gust::sim::StateSensorParams::perfect());
  scenario.imu = gust::sim::ImuParams::perfect();
  const double density = 0.3 * scenario.sim.vehicle.mass;
  scenario.add_disturbances = [density](gust::sim::Simulator<4>& sim) {
    sim.add_disturbance(std::make_unique<ReplayRandomWalkForce>(density));
  };
  return record_flight(scenario);
}

// The weight drop at 2 s of a 4 s hover.
const std::vector<gust_test::SimSample>& replay_sim_run() {
  static const std::vector<gust_test::SimSample> samples = record_weight_drop(4.0);
  return samples;
}

template <class Est>
std::vector<gust::io::ReplayRow> replay_direct(const std::vector<gust_test::LoggedSample>& logged, bool pwm) {
  Est est(gust::hummingbird_700g<double>(), gust::disturbance_tuning<double>(gust::SensorGrade::kMocap));
  std::vector<gust::io::ReplayRow> rows;
  for (const auto& l : logged) {
    const auto z = gust::VehicleMeasurement<double>::from_quaternion(l.p, l.v, l.q, l.omega);
    if (pwm) est.step_pwm(l.t, l.commands, l.voltage, z);
    else est.step(l.t, l.commands, l.voltage, z);
    gust::io::ReplayRow r;
    r.t = l.t;
    r.estimate = est.estimate();
    r.health = est.health();
    rows.push_back(r);
  }
  return rows;
}

template <class Est>
std::vector<gust::io::ReplayRow> replay_ulog(const std::vector<std::uint8_t>& bytes, std::size_t n,
                                             gust::io::ReplaySummary* summary, gust::io::UlogFile* file) {
  *file = gust::io::parse_ulog(bytes.data(), n);
  gust::io::ReplayLog log;
  std::string error;
  REQUIRE(gust::io::px4_replay_log(*file, {}, &log, &error));
  Est est(gust::hummingbird_700g<double>(), gust::disturbance_tuning<double>(gust::SensorGrade::kMocap));
  std::vector<gust::io::ReplayRow> rows;
  *summary = gust::io::replay(log, est, {}, [&](const gust::io::ReplayRow& r) { rows.push_back(r); }, [](double) {});
  return rows;
}

double max_difference(const std::vector<gust::io::ReplayRow>& a, const std::vector<gust::io::ReplayRow>& b) {
  double d = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    d = std::max(d, (a[i].estimate.force_W - b[i].estimate.force_W).cwiseAbs().maxCoeff());
    d = std::max(d, (a[i].estimate.torque_B - b[i].estimate.torque_B).cwiseAbs().maxCoeff());
    d = std::max(d, (a[i].estimate.force_cov - b[i].estimate.force_cov).cwiseAbs().maxCoeff());
    d = std::max(d, std::abs(a[i].t - b[i].t));
  }
  return d;
}

template <class Est>
void check_round_trip(bool older) {
  gust_test::Px4LogOptions o;
  o.older_topics = older;
  const gust_test::Px4SimLog log(replay_sim_run(), o);
  const auto direct = replay_direct<Est>(log.logged, older);
  gust::io::ReplaySummary sum;
  gust::io::UlogFile file;
  const auto rows = replay_ulog<Est>(log.writer.bytes, log.writer.bytes.size(), &sum, &file);
  REQUIRE(file.ok());
  CHECK(file.dropouts.size() == 1);
  CHECK(file.instances("battery_status").size() == 2);
  REQUIRE(rows.size() == direct.size());
  CHECK(max_difference(rows, direct) <= 1e-9);
  // The payload (0.1 kg) is seen before the cut at 2 s, and dropped after it.
  const auto at = [&](double t) {
    for (const auto& r : rows)
      if (r.t >= t) return r.estimate.force_W(2);
    return 0.0;
  };
  CHECK(at(1.9) == Approx(-0.981).margin(0.25));
  CHECK(at(3.9) == Approx(0.0).margin(0.25));
  CHECK(sum.steps == rows.size());
  CHECK(sum.time_in_health[static_cast<int>(gust::EstimatorHealth::kHealthy)] > 1.0);

  // The tail cut inside the last message: what was read replays the same.
  const std::size_t cut = log.writer.bytes.size() - 7;
  const auto part = replay_ulog<Est>(log.writer.bytes, cut, &sum, &file);
  CHECK(file.error.status == gust::io::UlogStatus::kTruncated);
  CHECK(file.error.offset == log.writer.starts.back());
  CHECK(part.size() + 1 >= direct.size());
  CHECK(max_difference(part, direct) <= 1e-9);
}

}  // namespace

TEST_CASE("ulog replay: EKF estimate equals the run fed directly", "[sim][io][replay]") {
  check_round_trip<ReplayEkf>(false);
}

TEST_CASE("ulog replay: the older topic names", "[sim][io][replay]") {
  check_round_trip<ReplayEkf>(true);
}

TEST_CASE("ulog replay: a missing topic names it and the alternatives", "[sim][io][replay]") {
  gust_test::UlogWriter w;
  w.format("vehicle_local_position:uint64_t timestamp;float x;float y;float z;float vx;float vy;float vz;");
  w.format("vehicle_attitude:uint64_t timestamp;float[4] q;");
  w.format("vehicle_angular_velocity:uint64_t timestamp;float[3] xyz;");
  w.add_logged(0, 0, "vehicle_local_position");
  w.add_logged(0, 1, "vehicle_attitude");
  w.add_logged(0, 2, "vehicle_angular_velocity");
  const auto f = gust::io::parse_ulog(w.bytes.data(), w.bytes.size());
  gust::io::ReplayLog log;
  std::string error;
  CHECK_FALSE(gust::io::px4_replay_log(f, {}, &log, &error));
  CHECK(error.find("no actuator_motors") != std::string::npos);
  CHECK(error.find("actuator_outputs") != std::string::npos);
  CHECK(error.find("--input wrench") != std::string::npos);
  gust::io::Px4ReplayOptions o;
  o.input = gust::io::ReplayInput::kNormalized;
  CHECK_FALSE(gust::io::px4_replay_log(f, o, &log, &error));
  CHECK(error.find("no vehicle_thrust_setpoint") != std::string::npos);
}

// Writes the logs and the directly fed reference for gust_replay's CTest cases (examples/);
// GUST_REPLAY_SECONDS sets another duration (a long log to time the replay on).
TEST_CASE("ulog replay: write the logs of the tool tests", "[.replay_files]") {
  const char* dir = std::getenv("GUST_REPLAY_DIR");
  REQUIRE(dir != nullptr);
  const char* seconds = std::getenv("GUST_REPLAY_SECONDS");
  const char* scenario = std::getenv("GUST_REPLAY_SCENARIO");
  const bool walk = scenario != nullptr && std::string(scenario) == "random_walk";
  gust_test::Px4LogOptions o;
  if (walk) {
    o.noise_pos = 0.005, o.noise_vel = 0.03, o.noise_att = 0.005, o.noise_rate = 0.01;
    o.dropout_calls = 0;
  }
  const double duration = seconds != nullptr ? std::atof(seconds) : 4.0;
  const gust_test::Px4SimLog log(walk ? record_random_walk(duration)
                                      : seconds != nullptr ? record_weight_drop(duration) : replay_sim_run(),
                                 o);
  const std::string d(dir);
  REQUIRE(log.writer.save(d + "/sim.ulg"));
  REQUIRE(log.writer.save(d + "/sim_truncated.ulg", log.writer.bytes.size() - 7));
  const auto write_direct = [&](const std::vector<gust::io::ReplayRow>& direct, const std::string& name) {
    std::FILE* f = std::fopen((d + name).c_str(), "w");
    REQUIRE(f != nullptr);
    std::fprintf(f, "t,f_x,f_y,f_z\n");
    for (const auto& r : direct)
      std::fprintf(f, "%.6f,%.17g,%.17g,%.17g\n", r.t, r.estimate.force_W(0), r.estimate.force_W(1), r.estimate.force_W(2));
    REQUIRE(std::fclose(f) == 0);
  };
  write_direct(replay_direct<ReplayEkf>(log.logged, false), "/sim_direct.csv");
  write_direct(replay_direct<ReplayUkf>(log.logged, false), "/sim_direct_ukf.csv");
  std::FILE* tr = std::fopen((d + "/sim_truth.csv").c_str(), "w");
  REQUIRE(tr != nullptr);
  std::fprintf(tr, "t,f_x,f_y,f_z\n");
  for (const auto& l : log.logged) std::fprintf(tr, "%.6f,%.17g,%.17g,%.17g\n", l.t, l.f_true(0), l.f_true(1), l.f_true(2));
  REQUIRE(std::fclose(tr) == 0);
  // The same run as CSV, in both frame conventions (the tool's column mapping).
  for (const bool ned : {false, true}) {
    std::FILE* c = std::fopen((d + (ned ? "/sim_ned.csv" : "/sim_enu.csv")).c_str(), "w");
    REQUIRE(c != nullptr);
    std::fprintf(c, "time_s,px,py,pz,vx,vy,vz,qw,qx,qy,qz,wx,wy,wz,m0,m1,m2,m3,vbat\n");
    for (const auto& l : log.logged) {
      const Eigen::Vector3d p = ned ? gust::enu_to_ned(l.p) : l.p, v = ned ? gust::enu_to_ned(l.v) : l.v;
      const Eigen::Vector3d w = ned ? gust::flu_to_frd(l.omega) : l.omega;
      const Eigen::Quaterniond q = ned ? gust::attitude_enu_flu_to_ned_frd(l.q) : l.q;
      std::fprintf(c, "%.6f", l.t);
      for (const double x : {p(0), p(1), p(2), v(0), v(1), v(2), q.w(), q.x(), q.y(), q.z(), w(0), w(1), w(2)})
        std::fprintf(c, ",%.17g", x);
      for (int i = 0; i < 4; ++i) std::fprintf(c, ",%.17g", l.commands(i));
      std::fprintf(c, ",%.17g\n", l.voltage);
    }
    REQUIRE(std::fclose(c) == 0);
  }
}
