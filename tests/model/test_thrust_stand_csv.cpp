// Tests of gust/model/thrust_stand_csv.hpp: the real RCbenchmark sample, generated export
// variants (BOM, ';' and tab delimiters, decimal commas, negative thrust, gf vs N, mojibake
// spellings of µ and ·, CRLF, quotes), plain CSVs, and malformed files, each of which must
// name the right line and column.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "gust/model/thrust_stand_csv.hpp"

namespace {

struct Row {
  double time, pwm, thrust_N, torque_Nm, voltage;
};

// A small, realistic step sequence (thrust grows with the command).
std::vector<Row> reference_rows() {
  std::vector<Row> rows;
  for (int k = 0; k <= 20; ++k) {
    const double u = k / 20.0;
    rows.push_back({0.05 * k, 1000.0 + 1000.0 * u, 0.01 + 0.3 * u + 5.5 * u * u,
                    1e-4 + 0.08 * u * u, 12.4 - 0.9 * u});
  }
  return rows;
}

struct Variant {
  char delim = ',';
  bool decimal_comma = false;
  bool bom = true;
  bool grams = false;        // Thrust (gf) instead of Thrust (N)
  bool negative = false;     // thrust and torque logged negative
  bool crlf = false;
  std::string micro = "\xC2\xB5";   // how "µ" is spelled
  std::string dot = "\xC2\xB7";     // how "·" is spelled
  bool quoted_header = false;
};

std::string number(double x, bool decimal_comma) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  std::string s(buf);
  if (decimal_comma)
    for (char& c : s)
      if (c == '.') c = ',';
  return s;
}

std::string make_rcbenchmark(const Variant& v) {
  const std::vector<std::string> header = {
      "Time (s)", "ESC signal (" + v.micro + "s)", "Servo 1 (" + v.micro + "s)", "AccX (g)",
      "Torque (N" + v.dot + "m)", std::string("Thrust (") + (v.grams ? "gf" : "N") + ")",
      "Voltage (V)", "Current (A)", "App message", ""};
  std::ostringstream os;
  const std::string eol = v.crlf ? "\r\n" : "\n";
  if (v.bom) os << "\xEF\xBB\xBF";
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (i) os << v.delim;
    if (v.quoted_header && !header[i].empty()) os << '"' << header[i] << '"';
    else os << header[i];
  }
  os << eol;
  const double sign = v.negative ? -1.0 : 1.0;
  for (const Row& r : reference_rows()) {
    const double thrust = sign * (v.grams ? r.thrust_N / 9.80665e-3 : r.thrust_N);
    const std::vector<std::string> cells = {number(r.time, v.decimal_comma),
                                            number(r.pwm, v.decimal_comma),
                                            "",
                                            number(-0.0625, v.decimal_comma),
                                            number(sign * r.torque_Nm, v.decimal_comma),
                                            number(thrust, v.decimal_comma),
                                            number(r.voltage, v.decimal_comma),
                                            number(1.5, v.decimal_comma),
                                            "",
                                            ""};
    for (std::size_t i = 0; i < cells.size(); ++i) os << (i ? std::string(1, v.delim) : "") << cells[i];
    os << eol;
  }
  return os.str();
}

void require_reference(const gust::ThrustStandLog& log) {
  const auto rows = reference_rows();
  REQUIRE(log.samples.size() == rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& s = log.samples[i];
    REQUIRE(s.time_s == Approx(rows[i].time).margin(1e-12));
    REQUIRE(s.command == Approx((rows[i].pwm - 1000.0) / 1000.0).margin(1e-12));
    REQUIRE(s.thrust_N == Approx(rows[i].thrust_N).epsilon(1e-12).margin(1e-15));
    REQUIRE(s.torque_Nm == Approx(rows[i].torque_Nm).epsilon(1e-12).margin(1e-15));
    REQUIRE(s.voltage == Approx(rows[i].voltage).epsilon(1e-12));
    REQUIRE(log.lines[i] == i + 2);
  }
}

// The error a malformed text produces (fails the test when it parses).
gust::ThrustStandCsvError error_of(const std::string& text,
                                   const gust::ThrustStandCsvOptions& o = {}) {
  try {
    gust::parse_thrust_stand_csv(text, o, "bad.csv");
  } catch (const gust::ThrustStandCsvError& e) {
    return e;
  }
  FAIL("expected a ThrustStandCsvError for:\n" << text);
  return gust::ThrustStandCsvError("", 0, 0, "");
}

}  // namespace

TEST_CASE("reads the real RCbenchmark sample as exported", "[model][csv][data]") {
  const std::string path = std::string(GUST_TEST_DATA_DIR) + "/thrust-stand/rcbenchmark-steps-1s.csv";
  const auto log = gust::read_thrust_stand_csv_file(path);
  std::cout << "[real sample] " << log.summary();
  REQUIRE(log.had_bom);
  REQUIRE(log.delimiter == ',');
  REQUIRE_FALSE(log.decimal_comma);
  REQUIRE(log.format == gust::CsvFormat::kRcbenchmark);
  REQUIRE(log.command_unit == gust::CommandUnit::kPwmMicroseconds);
  REQUIRE(log.thrust_unit == "gf");
  REQUIRE(log.torque_unit == "N\xC2\xB7m");
  REQUIRE(log.command_column == "ESC signal (\xC2\xB5s)");
  REQUIRE_FALSE(log.thrust_negated);
  REQUIRE(log.samples.size() == 2001);
  REQUIRE(log.data_rows == 2001);
  REQUIRE(log.skipped_rows == 0);
  // First and last rows of the file (values copied from the CSV text).
  const auto& first = log.samples.front();
  REQUIRE(first.command == 0.0);
  REQUIRE(first.thrust_N == Approx(0.18824050492747205 * 9.80665e-3).epsilon(1e-14));
  REQUIRE(first.voltage == Approx(4.0102858543396).epsilon(1e-14));
  REQUIRE(first.torque_Nm == Approx(0.0002949143088962883).epsilon(1e-14));
  REQUIRE(first.time_s == 0.0);
  const auto& last = log.samples.back();
  REQUIRE(last.command == 1.0);
  REQUIRE(last.thrust_N == Approx(18.211715203189016 * 9.80665e-3).epsilon(1e-14));
  REQUIRE(last.time_s == Approx(47.051365000000224).epsilon(1e-14));
  REQUIRE(log.lines.back() == 2002);
}

TEST_CASE("RCbenchmark export variants all read the same samples", "[model][csv]") {
  Variant base;
  SECTION("comma, BOM, N") { require_reference(gust::parse_thrust_stand_csv(make_rcbenchmark(base))); }
  SECTION("no BOM, CRLF") {
    Variant v = base;
    v.bom = false;
    v.crlf = true;
    const auto log = gust::parse_thrust_stand_csv(make_rcbenchmark(v));
    REQUIRE_FALSE(log.had_bom);
    require_reference(log);
  }
  SECTION("gram-force") {
    Variant v = base;
    v.grams = true;
    const auto log = gust::parse_thrust_stand_csv(make_rcbenchmark(v));
    REQUIRE(log.thrust_unit == "gf");
    require_reference(log);
  }
  SECTION("semicolon and decimal comma (European locale)") {
    Variant v = base;
    v.delim = ';';
    v.decimal_comma = true;
    const auto log = gust::parse_thrust_stand_csv(make_rcbenchmark(v));
    REQUIRE(log.delimiter == ';');
    REQUIRE(log.decimal_comma);
    require_reference(log);
  }
  SECTION("semicolon with decimal points") {
    Variant v = base;
    v.delim = ';';
    const auto log = gust::parse_thrust_stand_csv(make_rcbenchmark(v));
    REQUIRE(log.delimiter == ';');
    REQUIRE_FALSE(log.decimal_comma);
    require_reference(log);
  }
  SECTION("tab and decimal comma") {
    Variant v = base;
    v.delim = '\t';
    v.decimal_comma = true;
    const auto log = gust::parse_thrust_stand_csv(make_rcbenchmark(v));
    REQUIRE(log.delimiter == '\t');
    require_reference(log);
  }
  SECTION("thrust logged negative: refused unless the option says so; torque detected and negated") {
    Variant v = base;
    v.negative = true;
    v.grams = true;
    // Issue 11: the thrust used to be negated on a guess. It is refused, naming the column.
    const auto refused = error_of(make_rcbenchmark(v));
    INFO(refused.what());
    REQUIRE(refused.line() == 1);
    REQUIRE(refused.column() == 6);
    REQUIRE(refused.reason().find("falls with the command as logged") != std::string::npos);
    REQUIRE(refused.reason().find("--thrust-sign negated") != std::string::npos);
    gust::ThrustStandCsvOptions logged;
    logged.thrust_sign = gust::SignConvention::kAsLogged;
    REQUIRE(error_of(make_rcbenchmark(v), logged).reason().find("falls with the command") != std::string::npos);
    // Saying how the load cell is mounted reads it; the torque sign is still detected.
    gust::ThrustStandCsvOptions negated;
    negated.thrust_sign = gust::SignConvention::kNegated;
    const auto log = gust::parse_thrust_stand_csv(make_rcbenchmark(v), negated);
    REQUIRE(log.thrust_negated);
    REQUIRE(log.torque_negated);
    REQUIRE(log.thrust_sign_note.find("grows with the command; negated (option)") != std::string::npos);
    require_reference(log);
    gust::ThrustStandCsvOptions keep = negated;
    keep.torque_sign = gust::SignConvention::kAsLogged;
    const auto raw = gust::parse_thrust_stand_csv(make_rcbenchmark(v), keep);
    REQUIRE_FALSE(raw.torque_negated);
    REQUIRE(raw.samples.back().torque_Nm < 0.0);
    // A negation the data contradict is refused as well.
    const auto contradicted = error_of(make_rcbenchmark(base), negated);
    REQUIRE(contradicted.reason().find("falls with the command once negated") != std::string::npos);
    REQUIRE(contradicted.reason().find("do not negate it") != std::string::npos);
  }
  SECTION("spellings of µ and · (Greek mu, Latin-1, double-encoded, dot operator, N.m)") {
    const std::pair<std::string, std::string> spellings[] = {
        {"\xCE\xBC", "\xE2\x8B\x85"}, {"\xB5", "\xB7"}, {"\xC3\x82\xC2\xB5", "\xC3\x82\xC2\xB7"},
        {"u", "."}, {"\xC2\xB5", " "}, {"\xC2\xB5", ""}};
    for (const auto& sp : spellings) {
      Variant v = base;
      v.micro = sp.first;
      v.dot = sp.second;
      const auto log = gust::parse_thrust_stand_csv(make_rcbenchmark(v));
      REQUIRE(log.command_unit == gust::CommandUnit::kPwmMicroseconds);
      REQUIRE_FALSE(log.torque_column.empty());
      require_reference(log);
    }
  }
  SECTION("quoted header cells") {
    Variant v = base;
    v.quoted_header = true;
    require_reference(gust::parse_thrust_stand_csv(make_rcbenchmark(v)));
  }
  SECTION("custom PWM endpoints") {
    gust::ThrustStandCsvOptions o;
    o.pwm = {1100.0, 1900.0};
    const auto log = gust::parse_thrust_stand_csv(make_rcbenchmark(base), o);
    REQUIRE(log.samples.front().command == Approx(-0.125));
    REQUIRE(log.samples.back().command == Approx(1.125));
  }
}

TEST_CASE("plain CSV: header or not, normalized or PWM command", "[model][csv]") {
  const auto log = gust::parse_thrust_stand_csv(
      "command,voltage,thrust,torque\n0,12,0.01,0\n0.5,11.8,1.5,0.02\n1,11.5,5.9,0.08\n");
  REQUIRE(log.format == gust::CsvFormat::kPlain);
  REQUIRE(log.has_header);
  REQUIRE(log.command_unit == gust::CommandUnit::kNormalized);
  REQUIRE(log.samples.size() == 3);
  REQUIRE(log.samples[1].command == 0.5);
  REQUIRE(log.samples[1].thrust_N == 1.5);
  REQUIRE(log.samples[1].torque_Nm == 0.02);
  REQUIRE(std::isnan(log.samples[1].time_s));

  const auto pwm = gust::parse_thrust_stand_csv("command,voltage,thrust\n1000,12,0\n1500,12,1.5\n2000,12,5\n");
  REQUIRE(pwm.command_unit == gust::CommandUnit::kPwmMicroseconds);
  REQUIRE(pwm.samples[1].command == 0.5);
  REQUIRE(std::isnan(pwm.samples[1].torque_Nm));

  const auto bare = gust::parse_thrust_stand_csv("0;12,1;0,01\n0,5;11,9;1,5\n1;11,7;5,9\n");
  REQUIRE_FALSE(bare.has_header);
  REQUIRE(bare.delimiter == ';');
  REQUIRE(bare.decimal_comma);
  REQUIRE(bare.samples.size() == 3);
  REQUIRE(bare.lines.front() == 1);
  REQUIRE(bare.samples[1].voltage == Approx(11.9));
  REQUIRE(bare.samples[1].thrust_N == 1.5);

  const auto pct = gust::parse_thrust_stand_csv("throttle (%),voltage (V),thrust (N)\n0,12,0\n50,12,1.5\n100,12,5\n");
  REQUIRE(pct.command_unit == gust::CommandUnit::kPercent);
  REQUIRE(pct.samples[1].command == 0.5);

  // Extra columns, blank lines and rows with an empty required cell are ignored (counted).
  const auto gaps = gust::parse_thrust_stand_csv(
      "note,command,voltage,thrust\nx,0,12,0\n\ny,0.5,,1.5\nz,1,12,5\n,,,\n");
  REQUIRE(gaps.samples.size() == 2);
  REQUIRE(gaps.skipped_rows == 1);
  REQUIRE(gaps.skipped_lines == std::vector<std::size_t>{4});
  REQUIRE(gaps.lines == std::vector<std::size_t>{2, 5});

  // A flat thrust gives no evidence for a sign flip: kept as logged.
  std::string flat = "command,voltage,thrust\n";
  for (int k = 0; k < 40; ++k) flat += std::to_string(k / 39.0) + ",12," + (k % 2 ? "0.1" : "-0.1") + "\n";
  const auto f = gust::parse_thrust_stand_csv(flat);
  REQUIRE_FALSE(f.thrust_negated);
  REQUIRE(f.thrust_sign_note.find("no clear trend") != std::string::npos);
}

TEST_CASE("cells are finite after unit scaling, not only as written", "[model][csv][regression]") {
  // Issue 15: 1e308 kgf is a finite cell but +inf N; it used to be accepted.
  std::string text = "command,voltage,thrust (kgf)\n";
  for (int k = 0; k <= 10; ++k) text += std::to_string(k / 10.0) + ",12," + std::to_string(0.05 * k * k) + "\n";
  REQUIRE(gust::parse_thrust_stand_csv(text).samples.size() == 11);
  const auto e = error_of(text + "1,12,1e308\n");
  REQUIRE(e.line() == 13);
  REQUIRE(e.column() == 3);
  REQUIRE(std::string(e.what()).find("bad.csv:13:3: not a finite number in column 'thrust (kgf)' once converted to SI "
                                     "units: '1e308' gives inf") == 0);
  REQUIRE(error_of(text + "1,12,-1e308\n").reason().find("gives -inf") != std::string::npos);
  // The same for the torque and the time columns.
  const auto torque = error_of("command,voltage,thrust,torque (kgf.m)\n0,12,0,0\n1,12,1,1e308\n");
  REQUIRE(torque.column() == 4);
  REQUIRE(torque.reason().find("once converted to SI units") != std::string::npos);
  // Scaling down is harmless.
  const auto mv = gust::parse_thrust_stand_csv("command,voltage (mV),thrust\n0,12000,0\n0.5,11900,1\n1,11800,4\n");
  REQUIRE(mv.samples[1].voltage == Approx(11.9));
}

TEST_CASE("malformed thrust-stand files name the line and column", "[model][csv]") {
  SECTION("empty file") {
    const auto e = error_of("");
    REQUIRE(e.line() == 1);
    REQUIRE(std::string(e.what()).find("bad.csv:1: empty file") == 0);
    REQUIRE(error_of("\n  \n\n").line() == 1);
    REQUIRE(error_of("\xEF\xBB\xBF").line() == 1);
  }
  SECTION("header without data") {
    const auto e = error_of("\xEF\xBB\xBFTime (s),ESC signal (\xC2\xB5s),Thrust (N),Voltage (V)\n");
    REQUIRE(e.line() == 2);
    REQUIRE(e.reason().find("no data rows") != std::string::npos);
  }
  SECTION("missing required column") {
    const auto e = error_of("Time (s),ESC signal (\xC2\xB5s),Voltage (V)\n0,1000,12\n");
    REQUIRE(e.line() == 1);
    REQUIRE(e.column() == 0);
    REQUIRE(e.reason().find("missing required column: thrust") != std::string::npos);
    REQUIRE(error_of("thrust,voltage\n1,2\n").reason().find("missing required column: command") !=
            std::string::npos);
  }
  SECTION("non-numeric cell") {
    const auto e = error_of("command,voltage,thrust\n0,12,0\n0.5,12,1.5\n1,12,abc\n");
    REQUIRE(e.line() == 4);
    REQUIRE(e.column() == 3);
    REQUIRE(std::string(e.what()).find("bad.csv:4:3:") == 0);
    REQUIRE(e.reason().find("'abc'") != std::string::npos);
    REQUIRE(e.reason().find("'thrust'") != std::string::npos);
    // Trailing garbage is not a number.
    const auto d = error_of("command;voltage;thrust\n0;12;0\n0.5;12;1.5x\n");
    REQUIRE(d.line() == 3);
    REQUIRE(d.column() == 3);
    // Text in an ignored column is fine, in a used optional column it is not.
    REQUIRE(error_of("command,voltage,thrust,torque\n0,12,0,0\n1,12,5,n/a\n").column() == 4);
    REQUIRE(error_of("command,voltage,thrust\n0,12,nan\n").column() == 3);
  }
  SECTION("ragged rows") {
    const auto fewer = error_of("command,voltage,thrust,torque\n0,12,0,0\n0.5,12\n1,12,5,0\n");
    REQUIRE(fewer.line() == 3);
    REQUIRE(fewer.column() == 3);
    REQUIRE(fewer.reason().find("ragged row: 2 fields, the header has 4") != std::string::npos);
    const auto more = error_of("command,voltage,thrust\n0,12,0\n0.5,12,1.5,7\n");
    REQUIRE(more.line() == 3);
    REQUIRE(more.column() == 4);
    // Trailing empty fields are tolerated.
    REQUIRE(gust::parse_thrust_stand_csv("command,voltage,thrust\n0,12,0,,\n1,12,5\n").samples.size() == 2);
  }
  SECTION("units, duplicates, command ranges, quotes, headerless width") {
    const auto unit = error_of("ESC signal (\xC2\xB5s),Thrust (furlongs),Voltage (V)\n1000,0,12\n");
    REQUIRE(unit.line() == 1);
    REQUIRE(unit.column() == 2);
    REQUIRE(unit.reason().find("unsupported unit 'furlongs'") != std::string::npos);
    const auto dup = error_of("command,thrust,voltage,Thrust (gf)\n0,0,12,0\n");
    REQUIRE(dup.line() == 1);
    REQUIRE(dup.column() == 4);
    REQUIRE(dup.reason().find("second thrust column") != std::string::npos);
    const auto range = error_of("command,voltage,thrust\n0,12,0\n50,12,1\n100,12,5\n");
    REQUIRE(range.line() == 4);
    REQUIRE(range.column() == 1);
    REQUIRE(range.reason().find("neither a normalized command") != std::string::npos);
    const auto quote = error_of("command,voltage,thrust\n0,12,0\n\"0.5,12,1\n");
    REQUIRE(quote.line() == 3);
    REQUIRE(quote.column() == 1);
    REQUIRE(quote.reason().find("unterminated quote") != std::string::npos);
    const auto wide = error_of("0,12,0,0,0\n1,12,5,0,0\n");
    REQUIRE(wide.line() == 1);
    REQUIRE(wide.reason().find("3 or 4 columns") != std::string::npos);
    const auto empty_rows = error_of("command,voltage,thrust\n0,,0\n1,12,\n");
    REQUIRE(empty_rows.line() == 2);
    REQUIRE(empty_rows.reason().find("no complete data row") != std::string::npos);
    gust::ThrustStandCsvOptions rcb;
    rcb.format = gust::CsvFormat::kRcbenchmark;
    REQUIRE(error_of("command,voltage,thrust\n0,12,0\n", rcb).reason().find("not an RCbenchmark header") !=
            std::string::npos);
  }
  SECTION("missing file") {
    REQUIRE_THROWS_WITH(gust::read_thrust_stand_csv_file("/nonexistent/x.csv"),
                        Catch::Contains("cannot open"));
  }
}
