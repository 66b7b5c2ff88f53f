// Needs C++ exceptions (offline code: thrust-stand CSV import); #errors without them.
// Reads thrust-stand CSV logs into rotor samples for the calibration
// (gust/model/rotor_calibration.hpp), exactly as the stands export them:
//  - RCbenchmark / Tyto Robotics: UTF-8 (optionally with BOM), ',' or ';' or tab delimited,
//    headers like `ESC signal (µs)`, `Thrust (N)` / `Thrust (gf)` / `Thrust (kgf)`,
//    `Torque (N·m)`, `Voltage (V)`, `Time (s)`; extra columns are ignored.
//  - plain: `command,voltage,thrust[,torque]` (SI units) with or without a header; the
//    command is normalized [0, 1] or a PWM pulse width in µs (detected from the values).
// The CSV layer is detail/csv_tokenizer.hpp, the header detail/thrust_stand_columns.hpp, the
// units detail/thrust_stand_units.hpp, the sign decision detail/sign_trend.hpp; this file reads
// the data rows. Malformed input throws ThrustStandCsvError (thrust_stand_log.hpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <fstream>
#include <istream>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "gust/core/exceptions.hpp"
#include "gust/model/detail/csv_tokenizer.hpp"
#include "gust/model/detail/sign_trend.hpp"
#include "gust/model/detail/thrust_stand_columns.hpp"
#include "gust/model/detail/thrust_stand_units.hpp"
#include "gust/model/rotor_map.hpp"
#include "gust/model/rotor_sample.hpp"
#include "gust/model/thrust_stand_log.hpp"

namespace gust {

/// Parses a thrust-stand CSV held in memory. `source` names the input in error messages.
inline ThrustStandLog parse_thrust_stand_csv(std::string_view text,
                                             const ThrustStandCsvOptions& options = {},
                                             const std::string& source = "<input>") {
  validated(options);
  ThrustStandLog log;
  if (text.size() >= 3 && text.substr(0, 3) == "\xEF\xBB\xBF") {
    log.had_bom = true;
    text.remove_prefix(3);
  }

  const std::vector<std::string_view> lines = detail::split_lines(text);
  const detail::ColumnLayout layout = detail::read_header(lines, options, source, log);
  const std::size_t n_cols = layout.n_cols;
  const std::size_t c_cmd = layout.command, c_v = layout.voltage, c_f = layout.thrust, c_q = layout.torque,
                    c_t = layout.time;
  const std::vector<std::string>& names = layout.names;
  const bool decimal_comma_possible = layout.decimal_comma_possible;
  const double f_scale = layout.thrust_scale, q_scale = layout.torque_scale, v_scale = layout.voltage_scale,
               t_scale = layout.time_scale;
  CommandUnit cmd_unit = layout.command_unit;
  std::vector<std::string> fields;
  std::size_t bad_field = 0;

  // Data rows.
  std::vector<double> raw_cmd, thrust, torque;
  for (std::size_t li = layout.first_data; li < lines.size(); ++li) {
    const std::size_t line_no = li + 1;
    if (detail::trim(lines[li]).empty()) continue;
    if (!detail::split_csv_line(lines[li], log.delimiter, fields, bad_field))
      throw ThrustStandCsvError(source, line_no, bad_field, "unterminated quote");
    bool blank = true;
    for (const std::string& f : fields) blank = blank && f.empty();
    if (blank) continue;
    ++log.data_rows;
    if (fields.size() < n_cols)
      throw ThrustStandCsvError(source, line_no, fields.size() + 1,
                                "ragged row: " + std::to_string(fields.size()) +
                                    " fields, the header has " + std::to_string(n_cols));
    for (std::size_t i = n_cols; i < fields.size(); ++i)
      if (!fields[i].empty())
        throw ThrustStandCsvError(source, line_no, n_cols + 1,
                                  "ragged row: " + std::to_string(fields.size()) +
                                      " fields, the header has " + std::to_string(n_cols));
    if (fields[c_cmd].empty() || fields[c_v].empty() || fields[c_f].empty()) {
      ++log.skipped_rows;
      if (log.skipped_lines.size() < 10) log.skipped_lines.push_back(line_no);
      continue;
    }
    // A cell in SI units; finite before and after the scaling (1e308 kgf is no thrust).
    auto number = [&](std::size_t col, bool required, double scale) -> double {
      if (!required && fields[col].empty()) return std::numeric_limits<double>::quiet_NaN();
      double x = 0;
      if (!detail::parse_number(fields[col], decimal_comma_possible, x))
        throw ThrustStandCsvError(source, line_no, col + 1,
                                  "not a finite number in column '" + names[col] + "': '" +
                                      fields[col] + "'");
      if (decimal_comma_possible && fields[col].find(',') != std::string::npos)
        log.decimal_comma = true;
      const double si = x * scale;
      if (!std::isfinite(si))
        throw ThrustStandCsvError(source, line_no, col + 1,
                                  "not a finite number in column '" + names[col] + "' once converted to SI units: '" +
                                      fields[col] + "' gives " + (std::isnan(si) ? "nan" : si > 0 ? "inf" : "-inf"));
      return si;
    };
    RotorSample s;
    const double cmd = number(c_cmd, true, 1.0);
    s.voltage = number(c_v, true, v_scale);
    const double f = number(c_f, true, f_scale);
    const double q = c_q < n_cols ? number(c_q, false, q_scale) : std::numeric_limits<double>::quiet_NaN();
    s.time_s = c_t < n_cols ? number(c_t, false, t_scale) : std::numeric_limits<double>::quiet_NaN();
    raw_cmd.push_back(cmd);
    thrust.push_back(f);
    torque.push_back(q);
    log.samples.push_back(s);
    log.lines.push_back(line_no);
  }
  if (log.samples.empty()) {
    if (log.skipped_rows > 0)
      throw ThrustStandCsvError(source, log.skipped_lines.front(), 0,
                                "no complete data row: all " + std::to_string(log.skipped_rows) +
                                    " rows have an empty command, voltage or thrust cell");
    throw ThrustStandCsvError(source, lines.size() + 1 - (lines.back().empty() ? 1 : 0), 0,
                              "no data rows after the header");
  }

  // Command unit of a unit-less column, from the values.
  if (cmd_unit == CommandUnit::kAuto) {
    const auto mm = std::minmax_element(raw_cmd.begin(), raw_cmd.end());
    if (*mm.first >= -0.05 && *mm.second <= 1.05) {
      cmd_unit = CommandUnit::kNormalized;
    } else if (*mm.first >= 500.0 && *mm.second <= 2500.0) {
      cmd_unit = CommandUnit::kPwmMicroseconds;
    } else {
      const std::size_t bad = static_cast<std::size_t>(
          (*mm.first < -0.05 || (*mm.first > 1.05 && *mm.first < 500.0)) ? mm.first - raw_cmd.begin()
                                                                       : mm.second - raw_cmd.begin());
      std::ostringstream os;
      os << "command values span [" << *mm.first << ", " << *mm.second
         << "]: neither a normalized command in [0, 1] nor a PWM pulse width in µs; give the "
            "unit in the header, e.g. 'command (%)' or 'ESC signal (µs)'";
      throw ThrustStandCsvError(source, log.lines[bad], c_cmd + 1, os.str());
    }
  }
  log.command_unit = cmd_unit;
  for (std::size_t i = 0; i < log.samples.size(); ++i) {
    switch (cmd_unit) {
      case CommandUnit::kPwmMicroseconds: log.samples[i].command = command_from_pwm(raw_cmd[i], options.pwm); break;
      case CommandUnit::kPercent: log.samples[i].command = raw_cmd[i] / 100.0; break;
      default: log.samples[i].command = raw_cmd[i]; break;
    }
  }

  // Sign conventions.
  std::vector<double> cmds(log.samples.size());
  for (std::size_t i = 0; i < cmds.size(); ++i) cmds[i] = log.samples[i].command;
  // The thrust is never flipped on a guess: a thrust that falls with the command, as logged or
  // after the option's negation, is refused. The option only says how the load cell is mounted.
  log.thrust_negated = options.thrust_sign == SignConvention::kNegated;
  if (log.thrust_negated)
    for (double& f : thrust) f = -f;
  const char* how = options.thrust_sign == SignConvention::kNegated   ? "negated (option)"
                    : options.thrust_sign == SignConvention::kAsLogged ? "kept as logged (option)"
                                                                       : "kept as logged";
  std::string trend;
  switch (detail::trend_with_command(cmds, thrust, "thrust", trend)) {
    case detail::Trend::kFalls:
      throw ThrustStandCsvError(
          source, layout.header_index + 1, c_f + 1,
          trend + ": falls with the command " + (log.thrust_negated ? "once negated" : "as logged") +
              ". A thrust must grow with the command and its sign is not guessed: " +
              (log.thrust_negated ? "do not negate it (thrust_sign kAuto or kAsLogged)"
                                  : "if the load cell logs thrust negative, set thrust_sign kNegated "
                                    "(gust_fit_rotor_map --thrust-sign negated)") +
              "; otherwise check the command and thrust columns");
    case detail::Trend::kGrows: log.thrust_sign_note = trend + ": grows with the command; " + how; break;
    case detail::Trend::kUnclear:
      log.thrust_sign_note = trend + ": no clear trend (within 3 standard errors); " + how;
      break;
    case detail::Trend::kTooFewSamples: log.thrust_sign_note = std::string(how) + " (" + trend + ")"; break;
  }
  if (c_q < n_cols) {
    switch (options.torque_sign) {
      case SignConvention::kAuto:
        log.torque_negated = detail::detect_negated(cmds, torque, "torque", log.torque_sign_note);
        break;
      case SignConvention::kAsLogged: log.torque_sign_note = "kept as logged (option)"; break;
      case SignConvention::kNegated:
        log.torque_negated = true;
        log.torque_sign_note = "negated (option)";
        break;
    }
  }
  for (std::size_t i = 0; i < log.samples.size(); ++i) {
    log.samples[i].thrust_N = thrust[i];
    log.samples[i].torque_Nm = log.torque_negated ? -torque[i] : torque[i];
  }
  return log;
}

/// Reads a thrust-stand CSV from a stream (see parse_thrust_stand_csv).
inline ThrustStandLog read_thrust_stand_csv(std::istream& in, const ThrustStandCsvOptions& options = {},
                                            const std::string& source = "<input>") {
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  return parse_thrust_stand_csv(text, options, source);
}

/// Reads a thrust-stand CSV file; throws std::runtime_error when it cannot be opened.
inline ThrustStandLog read_thrust_stand_csv_file(const std::string& path,
                                                 const ThrustStandCsvOptions& options = {}) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open thrust-stand file '" + path + "'");
  return read_thrust_stand_csv(in, options, path);
}

}  // namespace gust
