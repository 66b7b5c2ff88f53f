// PX4's topics in a ULog (gust/io/ulog_reader.hpp) as a ReplayLog (gust/io/replay.hpp) in gust's
// frames: NED/FRD become ENU/FLU through gust's frame helpers (gust/geometry/frames.hpp). Reads
// the current topic names and, where a log lacks them, the older ones:
//   p, v       vehicle_local_position x y z vx vy vz (+ xy_valid z_valid v_xy_valid v_z_valid)
//   attitude   vehicle_attitude q[4]
//   rates      vehicle_angular_velocity xyz[3]; older logs: vehicle_attitude rollspeed …
//   ESC        actuator_motors control[i] (normalised, PX4 ≥ 1.14); older: actuator_outputs
//              output[i] (PWM µs). Rotor i is PX4's motor i + 1 (use the px4_* vehicle presets).
//   voltage    battery_status voltage_v (older: voltage_filtered_v)
//   wrench     vehicle_thrust_setpoint / vehicle_torque_setpoint xyz[3] (normalised, FRD),
//              scaled by the vehicle's maximum thrust and torque; older: actuator_controls_0
//   hover      hover_thrust_estimate hover_thrust; without it the parameter MPC_THR_HOVER
// A missing topic is an error naming it and the alternatives. Timestamps are the topics'
// `timestamp` field (the log's clock), in seconds.
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/geometry/frames.hpp"
#include "gust/io/replay.hpp"
#include "gust/io/ulog_reader.hpp"

namespace gust::io {

struct Px4ReplayOptions {
  ReplayInput input = ReplayInput::kEscNormalized;
  int rotors = 4;
  int actuator_instance = 0;  ///< multi_id of actuator_motors / actuator_outputs
  int battery_instance = 0;   ///< multi_id of battery_status
  double thrust_max = 0.0;    ///< [N] collective thrust at normalised thrust 1 (kWrench)
  Eigen::Vector3d torque_max = Eigen::Vector3d::Zero();  ///< [N·m] per FRD axis at normalised torque 1 (kWrench)
};

namespace detail {

// Fields of `topic` (instance `id`) into `out`, each sample converted by `convert(raw, row)`;
// false with `why` set when the topic or a field is missing.
template <class Convert>
bool read_topic(const UlogFile& f, const std::string& topic, int id, const std::vector<std::string>& fields,
                ReplaySeries& out, std::string& why, Convert&& convert) {
  const UlogSubscription* s = f.find(topic, id);
  if (s == nullptr) {
    why = "the log has no " + topic + (id != 0 ? " instance " + std::to_string(id) : std::string());
    const auto all = f.instances(topic);
    if (!all.empty()) why += " (it has " + std::to_string(all.size()) + " instance(s) from " +
                             std::to_string(all.front()->multi_id) + ")";
    return false;
  }
  std::vector<UlogLeaf> leaves(fields.size());
  for (std::size_t i = 0; i < fields.size(); ++i)
    if (!f.leaf(*s, fields[i], &leaves[i])) {
      why = "topic " + topic + " has no field " + fields[i];
      return false;
    }
  if (s->timestamp_offset < 0) {
    why = "topic " + topic + " has no timestamp";
    return false;
  }
  std::vector<double> raw(fields.size());
  std::vector<double> row(static_cast<std::size_t>(out.width));
  for (std::size_t k = 0; k < s->count(); ++k) {
    for (std::size_t i = 0; i < fields.size(); ++i) raw[i] = f.value(*s, k, leaves[i]);
    convert(raw.data(), row.data());
    out.push(static_cast<double>(s->timestamp(k)) * 1e-6, row.data());
  }
  out.source = topic + (id != 0 ? "[" + std::to_string(id) + "]" : std::string());
  return true;
}

inline std::vector<std::string> indexed(const std::string& name, int n) {
  std::vector<std::string> v;
  for (int i = 0; i < n; ++i) v.push_back(name + "[" + std::to_string(i) + "]");
  return v;
}

}  // namespace detail

/// Fills `out` from a PX4 log; false with `error` naming the missing topic and the alternatives.
inline bool px4_replay_log(const UlogFile& f, const Px4ReplayOptions& opt, ReplayLog* out, std::string* error) {
  ReplayLog log;
  log.input = opt.input;
  std::string why;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto fail = [&](const std::string& what) {
    *error = what;
    return false;
  };

  // Position and velocity, with the validity flags where the topic has them.
  const bool flags = f.has_field("vehicle_local_position", "xy_valid") && f.has_field("vehicle_local_position", "v_z_valid");
  std::vector<std::string> pv{"x", "y", "z", "vx", "vy", "vz"};
  if (flags) pv.insert(pv.end(), {"xy_valid", "z_valid", "v_xy_valid", "v_z_valid"});
  if (!detail::read_topic(f, "vehicle_local_position", 0, pv, log.pos_vel, why, [&](const double* r, double* o) {
        const bool ok[4] = {!flags || r[6] != 0, !flags || r[7] != 0, !flags || r[8] != 0, !flags || r[9] != 0};
        const Eigen::Vector3d p = ned_to_enu(Eigen::Vector3d(r[0], r[1], r[2]));
        const Eigen::Vector3d v = ned_to_enu(Eigen::Vector3d(r[3], r[4], r[5]));
        // NED → ENU swaps x and y: the horizontal flags go with both.
        o[0] = ok[0] ? p(0) : nan, o[1] = ok[0] ? p(1) : nan, o[2] = ok[1] ? p(2) : nan;
        o[3] = ok[2] ? v(0) : nan, o[4] = ok[2] ? v(1) : nan, o[5] = ok[3] ? v(2) : nan;
      }))
    return fail(why + ": position and velocity are needed for every step (PX4's EKF2 output; a CSV log "
                      "can give them from another source)");

  if (!detail::read_topic(f, "vehicle_attitude", 0, detail::indexed("q", 4), log.attitude, why,
                          [](const double* r, double* o) {
                            const Eigen::Quaterniond q =
                                attitude_ned_frd_to_enu_flu(Eigen::Quaterniond(r[0], r[1], r[2], r[3]));
                            o[0] = q.w(), o[1] = q.x(), o[2] = q.y(), o[3] = q.z();
                          }))
    return fail(why + ": the attitude is needed (no alternative topic)");

  const auto rate = [](const double* r, double* o) {
    const Eigen::Vector3d w = frd_to_flu(Eigen::Vector3d(r[0], r[1], r[2]));
    o[0] = w(0), o[1] = w(1), o[2] = w(2);
  };
  if (!detail::read_topic(f, "vehicle_angular_velocity", 0, detail::indexed("xyz", 3), log.rates, why, rate)) {
    std::string older;
    if (!detail::read_topic(f, "vehicle_attitude", 0, {"rollspeed", "pitchspeed", "yawspeed"}, log.rates, older, rate))
      return fail(why + ", and vehicle_attitude has no rollspeed/pitchspeed/yawspeed (logs before PX4 1.10): "
                        "the body rates are needed");
    log.notes.push_back("rates from vehicle_attitude rollspeed/pitchspeed/yawspeed (older log)");
  }

  const int n = opt.rotors;
  switch (opt.input) {
    case ReplayInput::kEscNormalized:
    case ReplayInput::kEscPwm: {
      log.commands.width = n;
      const auto copy = [n](const double* r, double* o) {
        for (int i = 0; i < n; ++i) o[i] = r[i];
      };
      if (detail::read_topic(f, "actuator_motors", opt.actuator_instance, detail::indexed("control", n), log.commands,
                             why, copy)) {
        log.input = ReplayInput::kEscNormalized;
      } else {
        std::string older;
        if (!detail::read_topic(f, "actuator_outputs", opt.actuator_instance, detail::indexed("output", n),
                                log.commands, older, copy))
          return fail(why + " (PX4 >= 1.14) and " + older + " (older logs): the ESC commands of --input esc. "
                      "Alternatives: --input wrench (vehicle_thrust_setpoint + vehicle_torque_setpoint) or "
                      "--input normalized (vehicle_thrust_setpoint + hover_thrust_estimate)");
        log.input = ReplayInput::kEscPwm;
        log.notes.push_back("ESC commands from actuator_outputs (PWM, older log)");
      }
      const auto volt = [](const double* r, double* o) { o[0] = r[0]; };
      if (!detail::read_topic(f, "battery_status", opt.battery_instance, {"voltage_v"}, log.voltage, why, volt)) {
        std::string older;
        if (!detail::read_topic(f, "battery_status", opt.battery_instance, {"voltage_filtered_v"}, log.voltage, older,
                                volt))
          return fail(why + ": the battery voltage is needed with ESC commands (--battery-instance picks another "
                            "battery; --input wrench or normalized need none)");
      }
      break;
    }
    case ReplayInput::kWrench: {
      if (!(opt.thrust_max > 0.0) || !(opt.torque_max.minCoeff() > 0.0))
        return fail("--input wrench needs the vehicle's thrust_max [N] and torque_max [N m] (vehicle file) to scale "
                    "PX4's normalised setpoints");
      ReplaySeries thrust{"", 1, {}, {}}, torque{"", 3, {}, {}};
      const auto thr = [&](const double* r, double* o) { o[0] = -r[2] * opt.thrust_max; };
      const auto tq = [&](const double* r, double* o) {
        const Eigen::Vector3d t = frd_to_flu(Eigen::Vector3d(r[0], r[1], r[2]).cwiseProduct(opt.torque_max));
        o[0] = t(0), o[1] = t(1), o[2] = t(2);
      };
      if (!detail::read_topic(f, "vehicle_thrust_setpoint", 0, detail::indexed("xyz", 3), thrust, why, thr))
        return fail(why + " (PX4 >= 1.14): the thrust of --input wrench. Alternative: --input esc "
                          "(actuator_motors or actuator_outputs + battery_status)");
      if (!detail::read_topic(f, "vehicle_torque_setpoint", 0, detail::indexed("xyz", 3), torque, why, tq))
        return fail(why + ": the torque of --input wrench. Alternative: --input normalized (torque unknown)");
      // One series of [T, η]: each thrust sample with the latest torque at or before it.
      std::size_t j = 0;
      for (std::size_t k = 0; k < thrust.size(); ++k) {
        const long i = detail::latest(torque, j, thrust.t[k]);
        const double row[4] = {thrust.row(k)[0], i < 0 ? nan : torque.row(static_cast<std::size_t>(i))[0],
                               i < 0 ? nan : torque.row(static_cast<std::size_t>(i))[1],
                               i < 0 ? nan : torque.row(static_cast<std::size_t>(i))[2]};
        log.wrench.push(thrust.t[k], row);
      }
      log.wrench.source = "vehicle_thrust_setpoint + vehicle_torque_setpoint";
      break;
    }
    case ReplayInput::kNormalized: {
      if (!detail::read_topic(f, "vehicle_thrust_setpoint", 0, {"xyz[2]"}, log.thrust_normalized, why,
                              [](const double* r, double* o) { o[0] = -r[0]; }))
        return fail(why + ": the thrust of --input normalized. Alternative: --input esc");
      if (!detail::read_topic(f, "hover_thrust_estimate", 0, {"hover_thrust"}, log.hover_thrust, why,
                              [](const double* r, double* o) { o[0] = r[0]; })) {
        const double h = f.parameter("MPC_THR_HOVER", nan);
        if (!std::isfinite(h))
          return fail(why + " and no parameter MPC_THR_HOVER: the hover thrust of --input normalized");
        log.hover_thrust.push(log.thrust_normalized.empty() ? 0.0 : log.thrust_normalized.t.front(), &h);
        log.hover_thrust.source = "parameter MPC_THR_HOVER";
        log.notes.push_back("hover thrust: the parameter MPC_THR_HOVER (no hover_thrust_estimate)");
      }
      break;
    }
  }
  for (const ReplaySeries* s : {&log.pos_vel, &log.attitude, &log.rates, &log.commands, &log.voltage, &log.wrench,
                                &log.thrust_normalized, &log.hover_thrust})
    if (!s->source.empty()) log.notes.push_back(s->source + ": " + std::to_string(s->size()) + " samples");
  log.sort();
  *out = std::move(log);
  return true;
}

}  // namespace gust::io
