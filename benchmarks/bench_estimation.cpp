// Benchmark of one predict + update of gust's disturbance EKF and UKF (issue 4's speed bar).
//
// Input: a CSV of closed-loop data (columns t, T, eta_x, eta_y, eta_z, p(3), v(3), roll, pitch,
// yaw, omega(3); a header line is skipped): row k holds the filter input u = [T, η] applied from
// t_k to t_{k+1} and the measurement fused at t_k. The simulator records one with
// `gust_weight_drop --inputs FILE` (benchmarks/data/weight_drop_mocap_inputs.csv is such a
// recording: the weight drop, mocap grade, EKF at 100 Hz, 16 s). Otherwise, by default, a built-in deterministic synthetic
// sequence: a 0.7 kg quadrotor at 100 Hz hovering and flying manoeuvres under a PD position /
// attitude controller, with external force and torque steps, and seeded measurement noise.
//
// Timing mode (default): prints min / median / p99 / max wall time per step.
// Instruction mode (--callgrind): runs exactly --steps steps of one filter between
// CALLGRIND_START_INSTRUMENTATION / CALLGRIND_STOP_INSTRUMENTATION, so under
//   valgrind --tool=callgrind --instr-atstart=no ./gust_bench_estimation --callgrind --filter ekf
// the instructions per step are the reported Ir divided by the printed step count.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#if defined(__has_include)
#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define GUST_HAVE_CALLGRIND 1
#endif
#endif
#ifndef GUST_HAVE_CALLGRIND
// Without valgrind's header (e.g. a cross build) --callgrind still runs the fixed-count loop;
// run valgrind with --toggle-collect=... or count the whole program instead.
#define CALLGRIND_START_INSTRUMENTATION
#define CALLGRIND_STOP_INSTRUMENTATION
#endif

#include "gust/estimation/disturbance_ekf.hpp"
#include "gust/estimation/disturbance_ukf.hpp"
#include "gust/geometry/euler.hpp"
#include "gust/model/rigid_body.hpp"

namespace {

struct Sample {
  double t = 0;
  double thrust = 0;
  Eigen::Vector3d eta = Eigen::Vector3d::Zero();
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero(), omega = Eigen::Vector3d::Zero();
};

gust::RigidBody<double>::Params vehicle(double mass, const Eigen::Vector3d& inertia) {
  gust::RigidBody<double>::Params p;
  p.mass = mass;
  p.inertia = inertia.asDiagonal();
  return p;
}

bool read_csv(const std::string& path, std::vector<Sample>* out) {
  std::ifstream in(path);
  if (!in) return false;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    for (char& c : line)
      if (c == ',' || c == ';' || c == '\t') c = ' ';
    std::istringstream ss(line);
    double v[17];
    int n = 0;
    while (n < 17 && ss >> v[n]) ++n;
    if (n < 17) continue;  // header or malformed line
    Sample s;
    s.t = v[0];
    s.thrust = v[1];
    s.eta = Eigen::Vector3d(v[2], v[3], v[4]);
    s.p = Eigen::Vector3d(v[5], v[6], v[7]);
    s.v = Eigen::Vector3d(v[8], v[9], v[10]);
    s.rpy = Eigen::Vector3d(v[11], v[12], v[13]);
    s.omega = Eigen::Vector3d(v[14], v[15], v[16]);
    out->push_back(s);
  }
  return out->size() >= 2;
}

// Hover with manoeuvres: PD position control to a moving reference, PD attitude control,
// RK4 truth at 1 kHz, filter samples at 100 Hz with Gaussian (seeded) measurement noise.
std::vector<Sample> synthetic_sequence(const gust::RigidBody<double>& body, int n) {
  std::vector<Sample> seq;
  seq.reserve(static_cast<std::size_t>(n));
  std::mt19937 gen(4242u);
  std::normal_distribution<double> nd(0.0, 1.0);
  const auto noise = [&](double s) { return Eigen::Vector3d(s * nd(gen), s * nd(gen), s * nd(gen)); };
  gust::RigidBodyState<double> x;
  x.p_W = Eigen::Vector3d(0, 0, 1);
  const double dt = 0.01;
  const int sub = 10;
  const double m = body.mass();
  for (int k = 0; k < n; ++k) {
    const double t = k * dt;
    const Eigen::Vector3d p_ref(1.5 * std::sin(0.4 * t), 1.0 * std::sin(0.8 * t), 1.0 + 0.3 * std::sin(0.25 * t));
    const Eigen::Vector3d a_des = 4.0 * (p_ref - x.p_W) - 3.0 * x.v_W + Eigen::Vector3d(0, 0, 9.81);
    const double thrust = m * a_des.norm();
    const Eigen::Vector3d z_des = a_des.normalized();
    const double yaw_ref = 0.5 * std::sin(0.2 * t);
    const Eigen::Vector3d x_c(std::cos(yaw_ref), std::sin(yaw_ref), 0);
    const Eigen::Vector3d y_des = z_des.cross(x_c).normalized();
    Eigen::Matrix3d R_des;
    R_des << y_des.cross(z_des), y_des, z_des;
    const Eigen::Matrix3d R = x.q_W_B.toRotationMatrix();
    const Eigen::Matrix3d E = 0.5 * (R_des.transpose() * R - R.transpose() * R_des);
    const Eigen::Vector3d e_R(E(2, 1), E(0, 2), E(1, 0));
    const Eigen::Vector3d eta = body.inertia() * (-60.0 * e_R - 12.0 * x.omega_B) +
                                x.omega_B.cross(body.inertia() * x.omega_B);
    gust::Wrench<double> w;
    w.thrust = thrust;
    w.eta_prop_B = eta;
    w.f_ext_W = t > 8.0 ? Eigen::Vector3d(0.4, -0.2, -0.98) : Eigen::Vector3d(0, 0, 0);
    w.eta_ext_B = t > 8.0 ? Eigen::Vector3d(0.02, -0.01, 0.0) : Eigen::Vector3d(0, 0, 0);
    Sample s;
    s.t = t;
    s.thrust = thrust;
    s.eta = eta;
    s.p = x.p_W + noise(0.002);
    s.v = x.v_W + noise(0.02);
    s.rpy = gust::euler_from_quaternion(x.q_W_B) + noise(0.005);
    s.omega = x.omega_B + noise(0.01);
    seq.push_back(s);
    for (int i = 0; i < sub; ++i) x = body.step_rk4(x, w, dt / sub);
  }
  return seq;
}

gust::VehicleMeasurement<double> measurement(const Sample& s) {
  return gust::VehicleMeasurement<double>::from_euler(s.p, s.v, s.rpy, s.omega);
}

template <class Filter>
int run(const char* name, const gust::DisturbanceFilterConfig<double>& cfg, const std::vector<Sample>& seq,
        long steps, bool callgrind, int repeats) {
  Filter f(cfg);
  // Measurements converted once, outside the measured loop.
  std::vector<gust::VehicleMeasurement<double>> z(seq.size());
  std::vector<gust::DisturbanceInput<double>> u(seq.size());
  for (std::size_t i = 0; i < seq.size(); ++i) {
    z[i] = measurement(seq[i]);
    if constexpr (Filter::kAttitudeForm == gust::AttitudeForm::kQuaternion) {
      z[i] = gust::VehicleMeasurement<double>::from_quaternion(seq[i].p, seq[i].v,
                                                               gust::quaternion_from_euler(seq[i].rpy), seq[i].omega);
    }
    u[i] = gust::make_disturbance_input(seq[i].thrust, seq[i].eta);
  }
  if (f.initialize(z[0]) != gust::Status::kOk) {
    std::fprintf(stderr, "%s: initialisation failed\n", name);
    return 1;
  }
  const std::size_t n = seq.size();
  if (callgrind) {
    long bad = 0;
    CALLGRIND_START_INSTRUMENTATION;
    for (long k = 0; k < steps; ++k) {
      const std::size_t i = 1 + static_cast<std::size_t>(k) % (n - 1);
      const double dt = seq[i].t - seq[i - 1].t;
      const gust::Status s1 = f.predict(u[i - 1], dt);
      const gust::Status s2 = f.update(z[i]);
      bad += (s1 != gust::Status::kOk) + (s2 != gust::Status::kOk);
    }
    CALLGRIND_STOP_INSTRUMENTATION;
    std::printf("%s: %ld steps instrumented (non-ok statuses: %ld); instructions/step = Ir / %ld\n", name,
                steps, bad, steps);
    std::printf("%s: final force estimate [%.4f %.4f %.4f] N\n", name, f.force()(0), f.force()(1), f.force()(2));
    return 0;
  }
  std::vector<double> times;
  times.reserve(static_cast<std::size_t>(repeats) * n);
  long bad = 0;
  for (int r = 0; r < repeats; ++r) {
    f.initialize(z[0]);
    for (std::size_t i = 1; i < n; ++i) {
      const double dt = seq[i].t - seq[i - 1].t;
      const auto t0 = std::chrono::steady_clock::now();
      const gust::Status s1 = f.predict(u[i - 1], dt);
      const gust::Status s2 = f.update(z[i]);
      const auto t1 = std::chrono::steady_clock::now();
      bad += (s1 != gust::Status::kOk) + (s2 != gust::Status::kOk);
      times.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
  }
  std::sort(times.begin(), times.end());
  const auto q = [&](double p) { return times[static_cast<std::size_t>(p * static_cast<double>(times.size() - 1))]; };
  std::printf("%s: %zu steps  min %.3f us  median %.3f us  p99 %.3f us  max %.3f us  (non-ok statuses: %ld)\n",
              name, times.size(), times.front(), q(0.5), q(0.99), times.back(), bad);
  std::printf("%s: final force estimate [%.4f %.4f %.4f] N, torque [%.4f %.4f %.4f] N m\n", name, f.force()(0),
              f.force()(1), f.force()(2), f.torque()(0), f.torque()(1), f.torque()(2));
  return 0;
}

void usage() {
  std::printf(
      "usage: gust_bench_estimation [--csv FILE] [--mass KG] [--inertia IXX,IYY,IZZ]\n"
      "                             [--filter ekf|ukf|both] [--steps N] [--repeats R] [--callgrind] [--no-gates]\n"
      "  --csv       closed-loop inputs: t,T,eta_x,eta_y,eta_z,p(3),v(3),roll,pitch,yaw,omega(3)\n"
      "  --steps     synthetic sequence length, and the step count of --callgrind (default 3000)\n"
      "  --callgrind run exactly --steps steps of one filter inside the instrumented region\n"
      "  --no-gates  the chi-square gates off (the defaults before they were on: same work as then)\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::string csv, which = "both";
  long steps = 3000;
  int repeats = 20;
  bool callgrind = false, gates = true;
  double mass = 0.7;
  Eigen::Vector3d inertia(0.007, 0.007, 0.012);  // gust::hummingbird_700g()
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--csv" && has) csv = argv[++i];
    else if (a == "--filter" && has) which = argv[++i];
    else if (a == "--steps" && has) steps = std::atol(argv[++i]);
    else if (a == "--repeats" && has) repeats = std::atoi(argv[++i]);
    else if (a == "--mass" && has) mass = std::atof(argv[++i]);
    else if (a == "--inertia" && has) {
      if (std::sscanf(argv[++i], "%lf,%lf,%lf", &inertia(0), &inertia(1), &inertia(2)) != 3) {
        usage();
        return 2;
      }
    } else if (a == "--callgrind") callgrind = true;
    else if (a == "--no-gates") gates = false;
    else {
      usage();
      return a == "--help" || a == "-h" ? 0 : 2;
    }
  }
  if (steps < 2 || repeats < 1 || (which != "ekf" && which != "ukf" && which != "both") ||
      (callgrind && which == "both")) {
    usage();
    std::fprintf(stderr, "(--callgrind needs --filter ekf or --filter ukf)\n");
    return 2;
  }
  gust::DisturbanceFilterConfig<double> cfg;
  cfg.body = vehicle(mass, inertia);
  if (!gates) cfg.gate_pos = cfg.gate_vel = cfg.gate_att = cfg.gate_rate = 0;
  std::vector<Sample> seq;
  if (!csv.empty()) {
    if (!read_csv(csv, &seq)) {
      std::fprintf(stderr, "cannot read at least two samples from %s\n", csv.c_str());
      return 1;
    }
    std::printf("input: %s (%zu samples)\n", csv.c_str(), seq.size());
  } else {
    seq = synthetic_sequence(gust::RigidBody<double>(cfg.body), static_cast<int>(std::min(steps, 20000L)) + 1);
    std::printf("input: synthetic hover with manoeuvres, 100 Hz (%zu samples)\n", seq.size());
  }
  int rc = 0;
  if (which == "ekf" || which == "both") rc |= run<gust::DisturbanceEkf<double>>("ekf", cfg, seq, steps, callgrind, repeats);
  if (which == "ukf" || which == "both") rc |= run<gust::DisturbanceUkf<double>>("ukf", cfg, seq, steps, callgrind, repeats);
  return rc;
}
