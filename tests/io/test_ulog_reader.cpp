// The ULog reader (gust/io/ulog_reader.hpp) on logs written by tests/helpers/ulog_writer.hpp:
// every message type round trip, nested formats, multi-instance topics, dropouts, appended data,
// and a small log truncated and corrupted at every byte offset (an error with the offset, never
// a crash or a hang); and the PX4 topic mapping of the setpoint inputs (gust/io/px4_ulog.hpp).
#include <catch2/catch.hpp>

#include <cstring>
#include <string>
#include <vector>

#include "gust/io/px4_ulog.hpp"
#include "gust/io/ulog_reader.hpp"
#include "helpers/ulog_writer.hpp"

using gust::io::UlogFile;
using gust::io::UlogLeaf;
using gust::io::UlogStatus;
using gust_test::UlogRecord;
using gust_test::UlogWriter;

namespace {

UlogFile parse(const std::vector<std::uint8_t>& b, std::size_t n) { return gust::io::parse_ulog(b.data(), n); }

// A log with one of every message kind, nested formats and two instances of a topic.
UlogWriter small_log() {
  UlogWriter w(1234567, true);
  w.info("sys_name", "PX4");
  w.info_u32("ver_hw_subtype", 7);
  w.multi_info("perf_top", "part one, ", false);
  w.multi_info("perf_top", "part two", true);
  w.param_float("MPC_THR_HOVER", 0.42f);
  w.param_int("CA_ROTOR_COUNT", 4);
  w.default_param_float("MPC_THR_HOVER", 0.5f, 1);
  w.format("esc_report:uint64_t timestamp;int32_t esc_rpm;float esc_voltage;");
  w.format("esc_status:uint64_t timestamp;uint8_t esc_count;uint8_t[3] _padding0;esc_report[2] esc;");
  w.format("pos:uint64_t timestamp;float x;double[2] yz;");
  w.add_logged(0, 0, "pos");
  w.add_logged(0, 1, "esc_status");
  w.add_logged(1, 2, "pos");
  for (int k = 0; k < 4; ++k) {
    const std::uint64_t t = 1000 * static_cast<std::uint64_t>(k);
    w.data(0, UlogRecord().u64(t).f32(0.5f * static_cast<float>(k)).f64(1.0 + k).f64(-2.0));
    w.data(2, UlogRecord().u64(t + 1).f32(-1.0f).f64(0).f64(k));
    if (k == 2) w.dropout(35);
  }
  w.data(1, UlogRecord().u64(5000).u8(2).zeros(3).u64(4999).i32(1200).f32(16.1f).u64(4998).i32(-5).f32(15.9f));
  w.log('6', 5100, "armed");
  w.tagged_log('4', 3, 5200, "tagged");
  w.sync();
  w.raw('Z', {1, 2, 3});  // a message type a later format may add: skipped
  w.param_float("MPC_THR_HOVER", 0.45f);
  w.remove_logged(2);
  w.add_logged(1, 2, "pos");  // re-subscribed: the records continue
  w.data(2, UlogRecord().u64(9000).f32(9.0f).f64(0).f64(9));
  return w;
}

}  // namespace

TEST_CASE("ulog reader: every message kind round trip", "[io][ulog]") {
  const UlogWriter w = small_log();
  const UlogFile f = parse(w.bytes, w.bytes.size());
  REQUIRE(f.ok());
  CHECK(f.version == 1);
  CHECK(f.start_timestamp == 1234567u);
  CHECK(f.has_default_parameters());
  CHECK_FALSE(f.has_appended_data());
  CHECK(f.info.at("sys_name").text == "PX4");
  CHECK(f.info.at("ver_hw_subtype").number == 7.0);
  REQUIRE(f.multi_info.at("perf_top").size() == 1);
  CHECK(f.multi_info.at("perf_top")[0].text == "part one, part two");
  CHECK(f.parameter("MPC_THR_HOVER", 0) == Approx(0.45));
  CHECK(f.parameter("CA_ROTOR_COUNT", 0) == 4.0);
  CHECK(f.parameter("MISSING", -1) == -1.0);
  REQUIRE(f.parameter_changes.size() == 1);
  CHECK(f.parameter_changes[0].first == 5000u);
  REQUIRE(f.default_parameters.size() == 1);
  CHECK(f.default_parameters[0].value == Approx(0.5));
  CHECK(f.default_parameters[0].default_types == 1);

  const auto* p0 = f.find("pos", 0);
  const auto* p1 = f.find("pos", 1);
  REQUIRE(p0 != nullptr);
  REQUIRE(p1 != nullptr);
  CHECK(f.instances("pos").size() == 2);
  REQUIRE(p0->count() == 4);
  REQUIRE(p1->count() == 5);
  UlogLeaf x, yz1, bad;
  REQUIRE(f.leaf(*p0, "x", &x));
  REQUIRE(f.leaf(*p0, "yz[1]", &yz1));
  CHECK_FALSE(f.leaf(*p0, "yz", &bad));      // an array needs an index
  CHECK_FALSE(f.leaf(*p0, "yz[2]", &bad));   // out of range
  CHECK_FALSE(f.leaf(*p0, "yz[]", &bad));
  CHECK_FALSE(f.leaf(*p0, "nope", &bad));
  CHECK(f.value(*p0, 3, x) == 1.5);
  CHECK(f.value(*p0, 2, yz1) == -2.0);
  CHECK(p0->timestamp(3) == 3000u);
  CHECK(p1->timestamp(4) == 9000u);

  const auto* esc = f.find("esc_status");
  REQUIRE(esc != nullptr);
  REQUIRE(esc->record_size == 8 + 1 + 3 + 2 * 16);
  UlogLeaf rpm, volt;
  REQUIRE(f.leaf(*esc, "esc[1].esc_rpm", &rpm));
  REQUIRE(f.leaf(*esc, "esc[0].esc_voltage", &volt));
  CHECK(f.value(*esc, 0, rpm) == -5.0);
  CHECK(f.value(*esc, 0, volt) == Approx(16.1));
  CHECK_FALSE(f.leaf(*esc, "esc[0]", &bad));  // a nested record is not a scalar

  REQUIRE(f.dropouts.size() == 1);
  CHECK(f.dropouts[0].duration_ms == 35);
  CHECK(f.dropouts[0].after_timestamp == 2001u);
  REQUIRE(f.logs.size() == 2);
  CHECK(f.logs[0].text == "armed");
  CHECK(f.logs[1].tagged);
  CHECK(f.logs[1].tag == 3);
  CHECK(f.logs[1].timestamp == 5200u);
  CHECK(f.sync_count == 1);
  CHECK(f.warning_count == 1);  // the unknown 'Z'
}

TEST_CASE("ulog reader: truncated at every byte offset keeps what was complete", "[io][ulog]") {
  const UlogWriter w = small_log();
  const auto full = parse(w.bytes, w.bytes.size());
  for (std::size_t cut = 0; cut < w.bytes.size(); ++cut) {
    const UlogFile f = parse(w.bytes, cut);
    INFO("cut at " << cut);
    if (cut < 16) {
      CHECK((f.error.status == UlogStatus::kTruncated || f.error.status == UlogStatus::kNotUlog));
      continue;
    }
    std::size_t complete = 0;  // messages entirely before the cut
    while (complete < w.starts.size() &&
           (complete + 1 < w.starts.size() ? w.starts[complete + 1] : w.bytes.size()) <= cut)
      ++complete;
    const bool at_boundary = complete == w.starts.size() || w.starts[complete] == cut;
    if (at_boundary) {
      CHECK(f.ok());
    } else {
      CHECK(f.error.status == UlogStatus::kTruncated);
      CHECK(f.error.offset == w.starts[complete]);
      CHECK(f.error.describe().find("at byte " + std::to_string(w.starts[complete])) != std::string::npos);
    }
    // Records of messages before the cut are all there.
    std::size_t records = 0;
    for (const auto& s : f.subscriptions) records += s.count();
    std::size_t expected = 0;
    for (std::size_t m = 0; m < complete; ++m) expected += w.bytes[w.starts[m] + 2] == 'D' ? 1 : 0;
    CHECK(records == expected);
  }
  CHECK(full.ok());
}

TEST_CASE("ulog reader: a byte corrupted anywhere gives a result or an error with its offset", "[io][ulog]") {
  const UlogWriter w = small_log();
  for (std::size_t i = 0; i < w.bytes.size(); ++i) {
    for (const std::uint8_t mask : {std::uint8_t{0xFF}, std::uint8_t{0x01}}) {
      std::vector<std::uint8_t> b = w.bytes;
      b[i] ^= mask;
      const UlogFile f = parse(b, b.size());
      if (!f.ok()) CHECK(f.error.describe().find(" at byte ") != std::string::npos);
      for (const auto& s : f.subscriptions) CHECK(s.data.size() % (s.record_size == 0 ? 1 : s.record_size) == 0);
    }
  }
}

TEST_CASE("ulog reader: corrupt messages are skipped to the next sync marker", "[io][ulog]") {
  UlogWriter w;
  w.format("t:uint64_t timestamp;float v;");
  w.add_logged(0, 7, "t");
  w.data(7, UlogRecord().u64(1).f32(1));
  const std::size_t garbage = w.bytes.size();
  w.bytes.insert(w.bytes.end(), {0x05, 0x00, 0x01, 9, 9, 9, 9, 9});  // type 0x01: not a message
  w.sync();
  w.data(7, UlogRecord().u64(2).f32(2));
  UlogFile f = parse(w.bytes, w.bytes.size());
  CHECK(f.ok());
  REQUIRE(f.find("t") != nullptr);
  CHECK(f.find("t")->count() == 2);
  REQUIRE(f.warnings.size() == 1);
  CHECK(f.warnings[0].offset == garbage);
  CHECK(f.warnings[0].message.find("invalid message type 1") != std::string::npos);

  gust::io::UlogOptions strict;
  strict.resync = false;
  f = gust::io::parse_ulog(w.bytes.data(), w.bytes.size(), strict);
  CHECK(f.error.status == UlogStatus::kCorrupt);
  CHECK(f.error.offset == garbage);
  CHECK(f.find("t")->count() == 1);
}

TEST_CASE("ulog reader: appended data after a message cut short", "[io][ulog]") {
  UlogWriter w;
  w.format("t:uint64_t timestamp;float v;");
  w.add_logged(0, 7, "t");
  w.data(7, UlogRecord().u64(1).f32(1));
  w.data(7, UlogRecord().u64(2).f32(2));
  w.bytes.resize(w.bytes.size() - 5);  // the logger stopped inside the second record
  w.mark_appended();
  w.data(7, UlogRecord().u64(3).f32(3));
  const UlogFile f = parse(w.bytes, w.bytes.size());
  CHECK(f.ok());
  CHECK(f.has_appended_data());
  const auto* t = f.find("t");
  REQUIRE(t != nullptr);
  REQUIRE(t->count() == 2);
  CHECK(t->timestamp(0) == 1u);
  CHECK(t->timestamp(1) == 3u);
  REQUIRE(f.warnings.size() == 1);
  CHECK(f.warnings[0].message.find("cut by the appended data") != std::string::npos);
}

TEST_CASE("ulog reader: bad files are refused with a reason", "[io][ulog]") {
  std::vector<std::uint8_t> text = {'h', 'e', 'l', 'l', 'o', ',', 'w', 'o', 'r', 'l', 'd', '\n', 1, 2, 3, 4, 5};
  CHECK(parse(text, text.size()).error.status == UlogStatus::kNotUlog);
  CHECK(parse(text, 0).error.status == UlogStatus::kTruncated);  // an empty file: a log cut at 0

  UlogWriter w;
  w.bytes[w.flag_bits_at + 3 + 8] = 0x02;  // an incompatible flag this reader does not know
  const UlogFile u = parse(w.bytes, w.bytes.size());
  CHECK(u.error.status == UlogStatus::kUnsupported);
  CHECK(u.error.offset == 16u);

  UlogWriter c;  // a format that nests itself, and one that nests an unknown format
  c.format("loop:uint64_t timestamp;loop inner;");
  c.format("orphan:uint64_t timestamp;missing m;");
  c.add_logged(0, 1, "loop");
  c.add_logged(0, 2, "orphan");
  c.data(1, UlogRecord().u64(1));
  const UlogFile l = parse(c.bytes, c.bytes.size());
  CHECK(l.ok());
  CHECK(l.warning_count == 2);
  CHECK(l.find("loop")->count() == 0);

  UlogWriter bad;
  bad.format("nocolon");
  const UlogFile b = gust::io::parse_ulog(bad.bytes.data(), bad.bytes.size(), {false});
  CHECK(b.error.status == UlogStatus::kCorrupt);
  CHECK(b.error.message.find("without ':'") != std::string::npos);

  // Found by tests/fuzz/fuzz_ulog.cpp: a field name twice in one format (there a scalar and an
  // array) made a laid-out field unreachable by its name. Such a format is refused.
  UlogWriter twice;
  twice.format("dup:uint64_t timestamp;float vy;float[2] vy;");
  twice.add_logged(0, 1, "dup");
  const UlogFile t = gust::io::parse_ulog(twice.bytes.data(), twice.bytes.size(), {false});
  CHECK(t.error.status == UlogStatus::kCorrupt);
  CHECK(t.error.message.find("defined twice") != std::string::npos);

  CHECK(gust::io::read_ulog("/nonexistent/x.ulg").error.status == UlogStatus::kReadError);
}

// gust/io/px4_ulog.hpp's mapping of the setpoint inputs: thrust and torque setpoints scaled by
// the vehicle's maxima and turned from FRD to FLU (--input wrench), the normalised thrust with
// the hover-thrust estimate or, without it, MPC_THR_HOVER (--input normalized); NED → ENU for p, v.
TEST_CASE("px4 topics: setpoint inputs and frames", "[io][ulog][px4]") {
  UlogWriter w;
  w.param_float("MPC_THR_HOVER", 0.4f);
  w.format("vehicle_local_position:uint64_t timestamp;float x;float y;float z;float vx;float vy;float vz;");
  w.format("vehicle_attitude:uint64_t timestamp;float[4] q;");
  w.format("vehicle_angular_velocity:uint64_t timestamp;float[3] xyz;");
  w.format("vehicle_thrust_setpoint:uint64_t timestamp;float[3] xyz;");
  w.format("vehicle_torque_setpoint:uint64_t timestamp;float[3] xyz;");
  w.format("hover_thrust_estimate:uint64_t timestamp;float hover_thrust;");
  const char* topics[] = {"vehicle_local_position", "vehicle_attitude", "vehicle_angular_velocity",
                          "vehicle_thrust_setpoint", "vehicle_torque_setpoint", "hover_thrust_estimate"};
  for (std::uint16_t i = 0; i < 6; ++i) w.add_logged(0, i, topics[i]);
  w.data(4, UlogRecord().u64(500).f32(0.1f).f32(0.2f).f32(-0.3f));  // torque before the thrust
  w.data(3, UlogRecord().u64(1000).f32(0).f32(0).f32(-0.5f));
  w.data(5, UlogRecord().u64(1000).f32(0.25f));
  w.data(1, UlogRecord().u64(1000).f32(1).f32(0).f32(0).f32(0));
  w.data(2, UlogRecord().u64(1000).f32(0.5f).f32(0.25f).f32(-1));
  w.data(0, UlogRecord().u64(1000).f32(1).f32(2).f32(-3).f32(0.5f).f32(0).f32(0));
  const UlogFile f = parse(w.bytes, w.bytes.size());
  REQUIRE(f.ok());
  gust::io::Px4ReplayOptions o;
  o.input = gust::io::ReplayInput::kWrench;
  gust::io::ReplayLog log;
  std::string error;
  CHECK_FALSE(gust::io::px4_replay_log(f, o, &log, &error));  // the maxima are needed
  CHECK(error.find("thrust_max") != std::string::npos);
  o.thrust_max = 20;
  o.torque_max = Eigen::Vector3d(1, 2, 3);
  REQUIRE(gust::io::px4_replay_log(f, o, &log, &error));
  REQUIRE(log.wrench.size() == 1);
  const double* u = log.wrench.row(0);
  CHECK(u[0] == Approx(10.0));                       // −(−0.5) × 20 N
  CHECK(u[1] == Approx(0.1));                        // FRD → FLU: x kept
  CHECK(u[2] == Approx(-0.4));                       // y negated, × 2
  CHECK(u[3] == Approx(0.9));                        // z negated, × 3
  REQUIRE(log.pos_vel.size() == 1);
  CHECK(log.pos_vel.row(0)[0] == Approx(2.0));       // NED (1, 2, −3) → ENU (2, 1, 3)
  CHECK(log.pos_vel.row(0)[1] == Approx(1.0));
  CHECK(log.pos_vel.row(0)[2] == Approx(3.0));
  CHECK(log.pos_vel.row(0)[4] == Approx(0.5));
  CHECK(log.rates.row(0)[1] == Approx(-0.25));
  CHECK(log.rates.row(0)[2] == Approx(1.0));
  // Level, nose north in NED/FRD is yaw π/2 in ENU/FLU.
  const Eigen::Quaterniond q(log.attitude.row(0)[0], log.attitude.row(0)[1], log.attitude.row(0)[2],
                             log.attitude.row(0)[3]);
  CHECK((q.toRotationMatrix() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm() < 1e-6);

  o.input = gust::io::ReplayInput::kNormalized;
  REQUIRE(gust::io::px4_replay_log(f, o, &log, &error));
  CHECK(log.thrust_normalized.row(0)[0] == Approx(0.5));
  CHECK(log.hover_thrust.row(0)[0] == Approx(0.25));
  CHECK(log.hover_thrust.source == "hover_thrust_estimate");
}
