// A simulator run as PX4 would log it: gust::sim's state-estimator output, ESC commands and
// battery voltage recorded at every estimator call, then written with PX4's topic names, field
// layouts and frames (NED/FRD, float32) through tests/helpers/ulog_writer.hpp — topics at
// different rates (attitude 50 Hz, battery 10 Hz, the rest 100 Hz), two battery instances, a
// dropout, optionally the older topic names (actuator_outputs in PWM, vehicle_attitude rates).
// `logged()` gives what the log holds for each kept call, in gust's frames, which is what the
// "fed directly" reference run is fed.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/geometry/frames.hpp"
#include "gust/geometry/so3.hpp"
#include "gust/model/vehicle.hpp"
#include "gust/sim/scenario.hpp"
#include "helpers/ulog_writer.hpp"

namespace gust_test {

struct SimSample {
  std::uint64_t t_us = 0;
  gust::RigidBodyState<double> z;
  Eigen::Vector4d commands = Eigen::Vector4d::Zero();
  double voltage = 0.0;
  Eigen::Vector3d f_true = Eigen::Vector3d::Zero();  ///< the simulator's external force at the call
};

/// Records every estimator call of a scenario run (the estimate it returns is not used).
class SimRecorder final : public gust::sim::EstimatorAdapter<4> {
 public:
  const char* name() const noexcept override { return "recorder"; }
  void attach(const gust::sim::Simulator<4>* sim) override { sim_ = sim; }
  void reset() override { samples.clear(); }
  gust::Status update(double t, const gust::sim::StateMeasurement& z, const Eigen::Vector4d& u, double v) override {
    samples.push_back({static_cast<std::uint64_t>(std::llround(t * 1e6)), z.state, u, v,
                       sim_ != nullptr ? sim_->truth().f_ext_W : Eigen::Vector3d::Zero()});
    return gust::Status::kOk;
  }
  gust::WrenchEstimate<double> estimate() const override { return {}; }
  std::vector<SimSample> samples;

 private:
  const gust::sim::Simulator<4>* sim_ = nullptr;
};

struct Px4LogOptions {
  bool older_topics = false;        ///< actuator_outputs (PWM) and vehicle_attitude rates
  std::size_t dropout_at = 150;     ///< calls [dropout_at, dropout_at + dropout_calls) are lost
  std::size_t dropout_calls = 5;
  std::uint16_t pwm_min = 1000, pwm_max = 2000;
  /// White noise added to what is logged (σ of p [m], v [m/s], attitude [rad], rates [rad/s]):
  /// a state estimator of known noise, for gust_tune's check.
  double noise_pos = 0, noise_vel = 0, noise_att = 0, noise_rate = 0;
  unsigned seed = 7;
};

/// One kept call as logged, in gust's frames (float32-rounded where PX4 logs floats).
struct LoggedSample {
  double t = 0.0;
  Eigen::Vector3d p, v, omega;
  Eigen::Quaterniond q;  ///< the attitude held at t (logged at 50 Hz)
  Eigen::Vector4d commands;  ///< normalised, or PWM µs with older_topics
  double voltage = 0.0;      ///< held at t (logged at 10 Hz)
  Eigen::Vector3d f_true;    ///< the simulator's external force (not logged)
};

class Px4SimLog {
 public:
  Px4SimLog(const std::vector<SimSample>& samples, const Px4LogOptions& o) : opt_(o) { build(samples); }
  UlogWriter writer;
  std::vector<LoggedSample> logged;

 private:
  static float f(double x) { return static_cast<float>(x); }
  static Eigen::Vector3d back(const Eigen::Vector3f& v) { return v.cast<double>(); }

  void build(const std::vector<SimSample>& samples) {
    UlogWriter& w = writer;
    w.info("sys_name", "gust-sim");
    w.param_int("CA_ROTOR_COUNT", 4);
    // The simulated vehicle's geometry as PX4's control allocation states it (FRD, KM > 0: CCW).
    const auto hb = gust::hummingbird_700g<double>();
    for (int i = 0; i < 4; ++i) {
      const std::string k = "CA_ROTOR" + std::to_string(i) + "_";
      w.param_float(k + "PX", static_cast<float>(hb.rotor_position_B(0, i)));
      w.param_float(k + "PY", static_cast<float>(-hb.rotor_position_B(1, i)));
      w.param_float(k + "KM", hb.rotor_spin[static_cast<std::size_t>(i)] == gust::RotorSpin::kCcw ? 0.05f : -0.05f);
    }
    w.param_float("MPC_THR_HOVER", 0.5f);
    w.format("vehicle_local_position:uint64_t timestamp;uint64_t timestamp_sample;bool xy_valid;bool z_valid;"
             "bool v_xy_valid;bool v_z_valid;float x;float y;float z;float vx;float vy;float vz;");
    w.format(opt_.older_topics ? "vehicle_attitude:uint64_t timestamp;float rollspeed;float pitchspeed;"
                                 "float yawspeed;float[4] q;"
                               : "vehicle_attitude:uint64_t timestamp;uint64_t timestamp_sample;float[4] q;");
    w.format("vehicle_angular_velocity:uint64_t timestamp;uint64_t timestamp_sample;float[3] xyz;");
    if (opt_.older_topics)
      w.format("actuator_outputs:uint64_t timestamp;uint32_t noutputs;float[16] output;uint8_t[4] _padding0;");
    else
      w.format("actuator_motors:uint64_t timestamp;uint64_t timestamp_sample;uint16_t reversible_flags;"
               "float[12] control;uint8_t[6] _padding0;");
    w.format("battery_status:uint64_t timestamp;float voltage_v;float current_a;uint8_t id;uint8_t[3] _padding0;");
    w.add_logged(0, 0, "vehicle_local_position");
    w.add_logged(0, 1, "vehicle_attitude");
    if (!opt_.older_topics) w.add_logged(0, 2, "vehicle_angular_velocity");
    w.add_logged(0, 3, opt_.older_topics ? "actuator_outputs" : "actuator_motors");
    w.add_logged(1, 4, "battery_status");  // a second battery, subscribed first: instance 1
    w.add_logged(0, 5, "battery_status");
    w.log('6', 0, "[gust] simulated flight");

    std::mt19937 gen(opt_.seed);
    std::normal_distribution<double> nd(0.0, 1.0);
    const auto noise = [&](double sd) { return Eigen::Vector3d(sd * nd(gen), sd * nd(gen), sd * nd(gen)); };
    Eigen::Quaternionf q_held(1, 0, 0, 0);
    float v_held = 0.0f;
    Eigen::Vector3f w_held = Eigen::Vector3f::Zero();  // older logs: the rates come with the attitude
    for (std::size_t k = 0; k < samples.size(); ++k) {
      SimSample s = samples[k];
      if (opt_.noise_pos > 0) {
        s.z.p_W += noise(opt_.noise_pos);
        s.z.v_W += noise(opt_.noise_vel);
        s.z.q_W_B = (s.z.q_W_B * gust::quaternion_exp(noise(opt_.noise_att))).normalized();
        s.z.omega_B += noise(opt_.noise_rate);
      }
      if (k == opt_.dropout_at) w.dropout(static_cast<std::uint16_t>(10 * opt_.dropout_calls));
      if (k >= opt_.dropout_at && k < opt_.dropout_at + opt_.dropout_calls) continue;
      const std::uint64_t t = s.t_us;
      const Eigen::Vector3f p = gust::enu_to_ned(s.z.p_W).cast<float>();
      const Eigen::Vector3f v = gust::enu_to_ned(s.z.v_W).cast<float>();
      const Eigen::Vector3f wf = gust::flu_to_frd(s.z.omega_B).cast<float>();
      // After the dropout every topic starts again at once.
      const bool resume = k == opt_.dropout_at + opt_.dropout_calls;
      if (k % 10 == 0 || resume) {
        v_held = f(s.voltage);
        w.data(5, UlogRecord().u64(t).f32(v_held).f32(10.0f).u8(0).zeros(3));
        w.data(4, UlogRecord().u64(t).f32(3.0f).f32(0.0f).u8(1).zeros(3));  // not the one to use
      }
      Eigen::Vector4f cmd = s.commands.cast<float>();
      if (opt_.older_topics) {
        UlogRecord r;
        r.u64(t).put(std::uint32_t{4});
        for (int i = 0; i < 4; ++i) {
          cmd(i) = std::round(f(opt_.pwm_min + s.commands(i) * (opt_.pwm_max - opt_.pwm_min)));
          r.f32(cmd(i));
        }
        w.data(3, r.zeros(12 * 4 + 4));
      } else {
        UlogRecord r;
        r.u64(t).u64(t).put(std::uint16_t{0});
        for (int i = 0; i < 4; ++i) r.f32(cmd(i));
        for (int i = 4; i < 12; ++i) r.f32(std::nanf(""));
        w.data(3, r.zeros(6));
      }
      if (k % 2 == 0 || resume) {
        const Eigen::Quaterniond qn = gust::attitude_enu_flu_to_ned_frd(s.z.q_W_B);
        q_held = Eigen::Quaternionf(f(qn.w()), f(qn.x()), f(qn.y()), f(qn.z()));
        UlogRecord r;
        r.u64(t);
        w_held = wf;
        if (opt_.older_topics) r.f32(wf(0)).f32(wf(1)).f32(wf(2));
        else r.u64(t);
        w.data(1, r.f32(q_held.w()).f32(q_held.x()).f32(q_held.y()).f32(q_held.z()));
      }
      if (!opt_.older_topics) w.data(2, UlogRecord().u64(t).u64(t).f32(wf(0)).f32(wf(1)).f32(wf(2)));
      w.data(0, UlogRecord().u64(t).u64(t).u8(1).u8(1).u8(1).u8(1).f32(p(0)).f32(p(1)).f32(p(2)).f32(v(0)).f32(v(1)).f32(v(2)));
      if (k % 100 == 0) w.sync();

      LoggedSample l;
      l.t = static_cast<double>(t) * 1e-6;
      l.p = gust::ned_to_enu(back(p));
      l.v = gust::ned_to_enu(back(v));
      l.omega = gust::frd_to_flu(back(opt_.older_topics ? w_held : wf));
      l.q = gust::attitude_ned_frd_to_enu_flu(q_held.cast<double>());
      l.commands = cmd.cast<double>();
      l.voltage = static_cast<double>(v_held);
      l.f_true = s.f_true;
      // The attitude is held for at most 20 ms: within the replay's 50 ms freshness.
      logged.push_back(l);
    }
  }
  Px4LogOptions opt_;
};

}  // namespace gust_test
