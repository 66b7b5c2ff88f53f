// Needs C++ exceptions (offline code: thrust-stand CSV import); #errors without them.
// Reads thrust-stand CSV logs into rotor samples for the calibration
// (gust/model/rotor_calibration.hpp), exactly as the stands export them:
//  - RCbenchmark / Tyto Robotics: UTF-8 (optionally with BOM), ',' or ';' or tab delimited,
//    headers like `ESC signal (µs)`, `Thrust (N)` / `Thrust (gf)` / `Thrust (kgf)`,
//    `Torque (N·m)`, `Voltage (V)`, `Time (s)`; extra columns are ignored. The `µ` and `·`
//    are matched in UTF-8, Latin-1/Windows-1252 and doubly-encoded ("Âµ") forms.
//  - plain: `command,voltage,thrust[,torque]` (SI units) with or without a header; the
//    command is normalized [0, 1] or a PWM pulse width in µs (detected from the values).
// Decimal commas are accepted when the delimiter is ';' or tab (European-locale exports).
// Thrust logged negative (a load cell mounted the other way) and the torque's sign (which
// follows the spin direction) are detected from the data and reported (see `ThrustStandLog`).
// Malformed input throws ThrustStandCsvError naming the 1-based line and column.
// Offline code: std::string, exceptions and allocation are fine.
#pragma once

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "gust/core/exceptions.hpp"
#include "gust/core/validate.hpp"
#include "gust/model/rotor_map.hpp"
#include "gust/model/rotor_sample.hpp"

namespace gust {

/// A malformed thrust-stand file: the message is "<source>:<line>:<column>: <reason>"
/// (column omitted when the problem is a whole line or the whole file).
class ThrustStandCsvError : public std::runtime_error {
 public:
  ThrustStandCsvError(const std::string& source, std::size_t line, std::size_t column,
                      const std::string& reason)
      : std::runtime_error(format(source, line, column, reason)),
        line_(line),
        column_(column),
        reason_(reason) {}
  std::size_t line() const noexcept { return line_; }      ///< 1-based.
  std::size_t column() const noexcept { return column_; }  ///< 1-based field index; 0 = n/a.
  const std::string& reason() const noexcept { return reason_; }

 private:
  static std::string format(const std::string& source, std::size_t line, std::size_t column,
                            const std::string& reason) {
    std::ostringstream os;
    os << source << ":" << line;
    if (column > 0) os << ":" << column;
    os << ": " << reason;
    return os.str();
  }
  std::size_t line_;
  std::size_t column_;
  std::string reason_;
};

enum class CsvFormat : std::uint8_t { kAuto, kRcbenchmark, kPlain };
enum class CommandUnit : std::uint8_t { kAuto, kNormalized, kPwmMicroseconds, kPercent };
enum class SignConvention : std::uint8_t {
  kAuto,      ///< Decide from the data: the magnitude must grow with the command.
  kAsLogged,  ///< Keep the logged sign.
  kNegated,   ///< The log is negative: negate.
};

struct ThrustStandCsvOptions {
  CsvFormat format = CsvFormat::kAuto;
  PwmRange<double> pwm;                        ///< Pulse widths of command 0 and 1.
  CommandUnit command_unit = CommandUnit::kAuto;  ///< For a command column without a unit.
  SignConvention thrust_sign = SignConvention::kAuto;
  SignConvention torque_sign = SignConvention::kAuto;

  Validation validate() const {
    Validation v("thrust_stand_csv");
    v.merge(pwm.validate());
    return v;
  }
};

struct ThrustStandLog {
  std::vector<RotorSample> samples;
  std::vector<std::size_t> lines;  ///< 1-based source line of each sample.
  CsvFormat format = CsvFormat::kAuto;  ///< As detected.
  char delimiter = ',';
  bool decimal_comma = false;
  bool had_bom = false;
  bool has_header = true;
  std::string time_column, command_column, voltage_column, thrust_column, torque_column;
  CommandUnit command_unit = CommandUnit::kAuto;  ///< As used.
  std::string thrust_unit = "N";
  std::string torque_unit = "N·m";
  bool thrust_negated = false;
  bool torque_negated = false;
  std::string thrust_sign_note;  ///< How the thrust sign was decided.
  std::string torque_sign_note;
  std::size_t data_rows = 0;     ///< Non-blank rows after the header.
  std::size_t skipped_rows = 0;  ///< Rows with an empty command, voltage or thrust cell.
  std::vector<std::size_t> skipped_lines;  ///< The first few of them.

  /// A few human-readable lines describing what was read and decided.
  std::string summary() const {
    std::ostringstream os;
    os << (format == CsvFormat::kRcbenchmark ? "RCbenchmark/Tyto" : "plain") << " CSV, delimiter '"
       << (delimiter == '\t' ? std::string("\\t") : std::string(1, delimiter)) << "'"
       << (decimal_comma ? ", decimal comma" : "") << (had_bom ? ", UTF-8 BOM" : "")
       << (has_header ? "" : ", no header") << "\n";
    os << samples.size() << " samples from " << data_rows << " data rows";
    if (skipped_rows > 0) os << " (" << skipped_rows << " rows with empty required cells skipped)";
    os << "\n";
    auto col = [](const std::string& c) { return c.empty() ? std::string("-") : "'" + c + "'"; };
    os << "columns: command " << col(command_column) << " ("
       << (command_unit == CommandUnit::kPwmMicroseconds
               ? "PWM µs"
               : command_unit == CommandUnit::kPercent ? "%" : "normalized")
       << "), voltage " << col(voltage_column) << ", thrust " << col(thrust_column) << " ("
       << thrust_unit << " -> N), torque " << col(torque_column);
    if (!torque_column.empty()) os << " (" << torque_unit << " -> N·m)";
    os << ", time " << col(time_column) << "\n";
    os << "thrust sign: " << thrust_sign_note << "\n";
    if (!torque_column.empty()) os << "torque sign: " << torque_sign_note << "\n";
    return os.str();
  }
};

namespace detail {

inline std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

// Splits one line at `delim`, honouring double quotes ("" inside quotes is a quote).
// Returns false (and the 1-based field of the problem) on an unterminated quote.
inline bool split_csv_line(std::string_view line, char delim, std::vector<std::string>& out,
                           std::size_t& bad_field) {
  out.clear();
  std::string cur;
  bool quoted = false;
  bool was_quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char ch = line[i];
    if (quoted) {
      if (ch == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          cur.push_back('"');
          ++i;
        } else {
          quoted = false;
        }
      } else {
        cur.push_back(ch);
      }
    } else if (ch == '"' && trim(cur).empty() && !was_quoted) {
      cur.clear();
      quoted = true;
      was_quoted = true;
    } else if (ch == delim) {
      out.push_back(was_quoted ? cur : std::string(trim(cur)));
      cur.clear();
      was_quoted = false;
    } else {
      cur.push_back(ch);
    }
  }
  if (quoted) {
    bad_field = out.size() + 1;
    return false;
  }
  out.push_back(was_quoted ? cur : std::string(trim(cur)));
  return true;
}

inline char detect_delimiter(std::string_view header) {
  std::size_t commas = 0, semis = 0, tabs = 0;
  bool quoted = false;
  for (const char ch : header) {
    if (ch == '"') quoted = !quoted;
    if (quoted) continue;
    commas += ch == ',';
    semis += ch == ';';
    tabs += ch == '\t';
  }
  // ';' and tab are never decimal marks, ',' can be: prefer them when present.
  if (tabs > 0) return '\t';
  if (semis > 0) return ';';
  return ',';
}

// Lower-cases ASCII and folds the spellings of µ and · that exports produce (UTF-8, Greek mu,
// Latin-1 single bytes, UTF-8 decoded as Latin-1 and re-encoded): µ -> 'u', · -> removed.
inline std::string fold_text(std::string_view s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    const auto next = [&](std::size_t k) {
      return i + k < s.size() ? static_cast<unsigned char>(s[i + k]) : 0u;
    };
    if (c == 0xC3 && next(1) == 0x82 && next(2) == 0xC2 && (next(3) == 0xB5 || next(3) == 0xB7)) {
      if (next(3) == 0xB5) out.push_back('u');
      i += 3;  // "Âµ" / "Â·": UTF-8 read as Latin-1 and saved again
    } else if (c == 0xC2 && (next(1) == 0xB5 || next(1) == 0xB7)) {
      if (next(1) == 0xB5) out.push_back('u');
      i += 1;
    } else if (c == 0xCE && next(1) == 0xBC) {  // Greek small mu
      out.push_back('u');
      i += 1;
    } else if (c == 0xE2 && ((next(1) == 0x8B && next(2) == 0x85) ||    // dot operator
                             (next(1) == 0x88 && next(2) == 0x99) ||    // bullet operator
                             (next(1) == 0x80 && next(2) == 0xA2))) {   // bullet
      i += 2;
    } else if (c == 0xB5) {  // Latin-1 / Windows-1252 micro sign
      out.push_back('u');
    } else if (c == 0xB7) {  // Latin-1 middle dot
    } else if (c >= 'A' && c <= 'Z') {
      out.push_back(static_cast<char>(c - 'A' + 'a'));
    } else {
      out.push_back(static_cast<char>(c));
    }
  }
  return out;
}

struct HeaderCell {
  std::string name;  // folded, single-spaced
  std::string unit;  // folded, without spaces, '.', '*' or '-'; empty when absent
};

inline HeaderCell parse_header_cell(std::string_view raw) {
  const std::string folded = fold_text(trim(raw));
  HeaderCell cell;
  std::string name = folded;
  const std::size_t open = folded.rfind('(');
  const std::size_t close = folded.rfind(')');
  if (open != std::string::npos && close != std::string::npos && close > open) {
    name = folded.substr(0, open);
    for (char ch : folded.substr(open + 1, close - open - 1))
      if (ch != ' ' && ch != '.' && ch != '*' && ch != '-' && ch != '_') cell.unit.push_back(ch);
  } else {
    // "thrust_n" / "thrust [n]" style units are not parsed: the name must match exactly.
    const std::size_t sq = folded.find('[');
    const std::size_t sqc = folded.rfind(']');
    if (sq != std::string::npos && sqc != std::string::npos && sqc > sq) {
      name = folded.substr(0, sq);
      for (char ch : folded.substr(sq + 1, sqc - sq - 1))
        if (ch != ' ' && ch != '.' && ch != '*' && ch != '-' && ch != '_') cell.unit.push_back(ch);
    }
  }
  std::string collapsed;
  for (char ch : name) {
    if (ch == '_' || ch == '\t') ch = ' ';
    if (ch == ' ' && (collapsed.empty() || collapsed.back() == ' ')) continue;
    collapsed.push_back(ch);
  }
  while (!collapsed.empty() && collapsed.back() == ' ') collapsed.pop_back();
  cell.name = collapsed;
  return cell;
}

// The unit as written in a header cell ("gf" of "Thrust (gf)"), for reports.
inline std::string raw_unit(const std::string& cell) {
  for (const auto& br : {std::make_pair('(', ')'), std::make_pair('[', ']')}) {
    const std::size_t open = cell.rfind(br.first);
    const std::size_t close = cell.rfind(br.second);
    if (open != std::string::npos && close != std::string::npos && close > open)
      return std::string(trim(std::string_view(cell).substr(open + 1, close - open - 1)));
  }
  return {};
}

enum class Role : std::uint8_t { kNone, kTime, kCommand, kVoltage, kThrust, kTorque };

inline Role role_of(const std::string& name) {
  auto any = [&](std::initializer_list<const char*> names) {
    return std::any_of(names.begin(), names.end(), [&](const char* n) { return name == n; });
  };
  if (any({"time"})) return Role::kTime;
  if (any({"esc signal", "esc", "esc command", "command", "u", "u esc", "throttle", "pwm"}))
    return Role::kCommand;
  if (any({"voltage", "v", "battery voltage", "vbat"})) return Role::kVoltage;
  if (any({"thrust", "f"})) return Role::kThrust;
  if (any({"torque", "eta"})) return Role::kTorque;
  return Role::kNone;
}

inline const char* role_name(Role r) {
  switch (r) {
    case Role::kTime: return "time";
    case Role::kCommand: return "command";
    case Role::kVoltage: return "voltage";
    case Role::kThrust: return "thrust";
    case Role::kTorque: return "torque";
    case Role::kNone: break;
  }
  return "none";
}

// Parses a finite number; `decimal_comma` turns ',' into '.'. Returns false when not a number.
inline bool parse_number(std::string_view cell, bool decimal_comma, double& value) {
  std::string s(trim(cell));
  if (decimal_comma) std::replace(s.begin(), s.end(), ',', '.');
  std::size_t start = 0;
  if (!s.empty() && s[0] == '+') start = 1;
  if (start >= s.size()) return false;
  const char* first = s.data() + start;
  const char* last = s.data() + s.size();
  const auto res = std::from_chars(first, last, value);
  return res.ec == std::errc() && res.ptr == last && std::isfinite(value);
}

// Scale factors to SI for the supported units (µ and · already folded away).
inline bool thrust_scale(const std::string& unit, double& scale) {
  if (unit.empty() || unit == "n") scale = 1.0;
  else if (unit == "gf" || unit == "g") scale = 9.80665e-3;
  else if (unit == "kgf" || unit == "kg") scale = 9.80665;
  else if (unit == "lbf") scale = 4.4482216152605;
  else if (unit == "ozf") scale = 0.27801385095378125;
  else return false;
  return true;
}
inline bool torque_scale(const std::string& unit, double& scale) {
  if (unit.empty() || unit == "nm") scale = 1.0;
  else if (unit == "nmm") scale = 1e-3;
  else if (unit == "kgfm") scale = 9.80665;
  else if (unit == "lbfft") scale = 1.3558179483314004;
  else if (unit == "ozfin") scale = 7.0615518333333e-3;
  else return false;
  return true;
}

// Decides whether a quantity that must grow with the command was logged negated: compares
// the mean of the top and bottom quarters of the samples by command; the trend counts only
// when it exceeds 3 standard errors.
inline bool detect_negated(const std::vector<double>& command, const std::vector<double>& value,
                           const char* what, std::string& note) {
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < value.size(); ++i)
    if (std::isfinite(value[i])) idx.push_back(i);
  std::ostringstream os;
  if (idx.size() < 8) {
    os << "kept as logged (too few samples to detect a trend)";
    note = os.str();
    return false;
  }
  std::stable_sort(idx.begin(), idx.end(),
                   [&](std::size_t x, std::size_t y) { return command[x] < command[y]; });
  const std::size_t q = idx.size() / 4;
  auto stats = [&](std::size_t from, std::size_t to, double& mean, double& var) {
    mean = 0;
    for (std::size_t k = from; k < to; ++k) mean += value[idx[k]];
    mean /= static_cast<double>(to - from);
    var = 0;
    for (std::size_t k = from; k < to; ++k) var += (value[idx[k]] - mean) * (value[idx[k]] - mean);
    var /= static_cast<double>(std::max<std::size_t>(to - from - 1, 1));
  };
  double m_lo, v_lo, m_hi, v_hi;
  stats(0, q, m_lo, v_lo);
  stats(idx.size() - q, idx.size(), m_hi, v_hi);
  const double diff = m_hi - m_lo;
  const double se = std::sqrt(v_lo / static_cast<double>(q) + v_hi / static_cast<double>(q));
  os << what << " mean " << m_hi << " over the top quarter of commands vs " << m_lo
     << " over the bottom quarter";
  if (diff < -3.0 * se) {
    os << ": falls with the command, so it was logged negative; negated";
    note = os.str();
    return true;
  }
  if (diff > 3.0 * se)
    os << ": grows with the command; kept as logged";
  else
    os << ": no clear trend (within 3 standard errors); kept as logged";
  note = os.str();
  return false;
}

}  // namespace detail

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

  // Physical lines (1-based numbers), '\r\n' and '\n' endings.
  std::vector<std::string_view> lines;
  {
    std::size_t pos = 0;
    while (pos <= text.size()) {
      const std::size_t nl = text.find('\n', pos);
      std::string_view line = text.substr(pos, nl == std::string_view::npos ? text.size() - pos : nl - pos);
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      lines.push_back(line);
      if (nl == std::string_view::npos) break;
      pos = nl + 1;
    }
  }
  std::size_t header_idx = 0;
  while (header_idx < lines.size() && detail::trim(lines[header_idx]).empty()) ++header_idx;
  if (header_idx >= lines.size())
    throw ThrustStandCsvError(source, 1, 0, "empty file: no header and no data");

  const std::string_view header_line = lines[header_idx];
  log.delimiter = detail::detect_delimiter(header_line);
  std::vector<std::string> fields;
  std::size_t bad_field = 0;
  if (!detail::split_csv_line(header_line, log.delimiter, fields, bad_field))
    throw ThrustStandCsvError(source, header_idx + 1, bad_field, "unterminated quote");

  // A first line made only of numbers is a headerless plain file: command, voltage, thrust[, torque].
  bool decimal_comma_possible = log.delimiter != ',';
  bool all_numeric = !fields.empty();
  for (const std::string& f : fields) {
    double x;
    all_numeric = all_numeric && detail::parse_number(f, decimal_comma_possible, x);
  }
  const std::size_t n_cols = fields.size();
  std::vector<detail::Role> roles(n_cols, detail::Role::kNone);
  std::vector<std::string> units(n_cols);
  std::vector<std::string> names(n_cols);
  std::size_t first_data = header_idx + 1;
  if (all_numeric) {
    if (options.format == CsvFormat::kRcbenchmark)
      throw ThrustStandCsvError(source, header_idx + 1, 1,
                                "expected an RCbenchmark header line, found numbers");
    if (n_cols < 3 || n_cols > 4)
      throw ThrustStandCsvError(source, header_idx + 1, 0,
                                "a headerless file must have 3 or 4 columns "
                                "(command, voltage, thrust[, torque]); found " +
                                    std::to_string(n_cols));
    log.has_header = false;
    log.format = CsvFormat::kPlain;
    const detail::Role order[] = {detail::Role::kCommand, detail::Role::kVoltage,
                                  detail::Role::kThrust, detail::Role::kTorque};
    const char* plain_names[] = {"command", "voltage", "thrust", "torque"};
    for (std::size_t i = 0; i < n_cols; ++i) {
      roles[i] = order[i];
      names[i] = plain_names[i];
    }
    first_data = header_idx;
  } else {
    for (std::size_t i = 0; i < n_cols; ++i) {
      const detail::HeaderCell cell = detail::parse_header_cell(fields[i]);
      names[i] = fields[i];
      units[i] = cell.unit;
      const detail::Role r = detail::role_of(cell.name);
      if (r == detail::Role::kNone) continue;
      for (std::size_t j = 0; j < i; ++j)
        if (roles[j] == r)
          throw ThrustStandCsvError(source, header_idx + 1, i + 1,
                                    std::string("second ") + detail::role_name(r) + " column '" +
                                        fields[i] + "' (first is column " + std::to_string(j + 1) +
                                        " '" + fields[j] + "')");
      roles[i] = r;
    }
    const auto esc_it = std::find(roles.begin(), roles.end(), detail::Role::kCommand);
    const bool rcb = esc_it != roles.end() &&
                     detail::parse_header_cell(fields[static_cast<std::size_t>(esc_it - roles.begin())])
                             .name.rfind("esc", 0) == 0;
    log.format = rcb ? CsvFormat::kRcbenchmark : CsvFormat::kPlain;
    if (options.format == CsvFormat::kRcbenchmark && !rcb)
      throw ThrustStandCsvError(source, header_idx + 1, 0,
                                "not an RCbenchmark header: no 'ESC signal (µs)' column");
    if (options.format == CsvFormat::kPlain) log.format = CsvFormat::kPlain;
  }

  // Required columns and unit checks.
  auto column_of = [&](detail::Role r) -> std::size_t {
    for (std::size_t i = 0; i < n_cols; ++i)
      if (roles[i] == r) return i;
    return n_cols;
  };
  const std::size_t c_cmd = column_of(detail::Role::kCommand);
  const std::size_t c_v = column_of(detail::Role::kVoltage);
  const std::size_t c_f = column_of(detail::Role::kThrust);
  const std::size_t c_q = column_of(detail::Role::kTorque);
  const std::size_t c_t = column_of(detail::Role::kTime);
  for (const auto& req : {std::make_pair(c_cmd, "command ('ESC signal (µs)' or 'command')"),
                          std::make_pair(c_v, "voltage ('Voltage (V)' or 'voltage')"),
                          std::make_pair(c_f, "thrust ('Thrust (N)', 'Thrust (gf)' or 'thrust')")}) {
    if (req.first == n_cols) {
      std::string have;
      for (std::size_t i = 0; i < n_cols; ++i) have += (i ? ", '" : "'") + fields[i] + "'";
      throw ThrustStandCsvError(source, header_idx + 1, 0,
                                std::string("missing required column: ") + req.second +
                                    "; the header has " + have);
    }
  }
  auto unit_error = [&](std::size_t col, const std::string& what) {
    throw ThrustStandCsvError(source, header_idx + 1, col + 1,
                              "unsupported unit '" + units[col] + "' in column '" + names[col] +
                                  "' (" + what + ")");
  };
  double f_scale = 1.0, q_scale = 1.0, v_scale = 1.0, t_scale = 1.0;
  if (!detail::thrust_scale(units[c_f], f_scale)) unit_error(c_f, "use N, gf, kgf, lbf or ozf");
  if (!units[c_f].empty()) log.thrust_unit = detail::raw_unit(fields[c_f]);
  if (c_q < n_cols) {
    if (!detail::torque_scale(units[c_q], q_scale))
      unit_error(c_q, "use N·m, N·mm, kgf·m, lbf·ft or ozf·in");
    if (!units[c_q].empty()) log.torque_unit = detail::raw_unit(fields[c_q]);
  }
  if (units[c_v] == "mv") v_scale = 1e-3;
  else if (!units[c_v].empty() && units[c_v] != "v") unit_error(c_v, "use V or mV");
  if (c_t < n_cols) {
    if (units[c_t] == "ms") t_scale = 1e-3;
    else if (!units[c_t].empty() && units[c_t] != "s") unit_error(c_t, "use s or ms");
  }
  CommandUnit cmd_unit = options.command_unit;
  if (units[c_cmd] == "us") cmd_unit = CommandUnit::kPwmMicroseconds;
  else if (units[c_cmd] == "%") cmd_unit = CommandUnit::kPercent;
  else if (!units[c_cmd].empty()) unit_error(c_cmd, "use µs or %, or no unit");
  if (log.has_header) {
    log.command_column = fields[c_cmd];
    log.voltage_column = fields[c_v];
    log.thrust_column = fields[c_f];
    if (c_q < n_cols) log.torque_column = fields[c_q];
    if (c_t < n_cols) log.time_column = fields[c_t];
  } else {
    log.command_column = "command";
    log.voltage_column = "voltage";
    log.thrust_column = "thrust";
    if (c_q < n_cols) log.torque_column = "torque";
  }

  // Data rows.
  std::vector<double> raw_cmd, thrust, torque;
  for (std::size_t li = first_data; li < lines.size(); ++li) {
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
    auto number = [&](std::size_t col, bool required) -> double {
      if (!required && fields[col].empty()) return std::numeric_limits<double>::quiet_NaN();
      double x = 0;
      if (!detail::parse_number(fields[col], decimal_comma_possible, x))
        throw ThrustStandCsvError(source, line_no, col + 1,
                                  "not a finite number in column '" + names[col] + "': '" +
                                      fields[col] + "'");
      if (decimal_comma_possible && fields[col].find(',') != std::string::npos)
        log.decimal_comma = true;
      return x;
    };
    RotorSample s;
    const double cmd = number(c_cmd, true);
    s.voltage = number(c_v, true) * v_scale;
    const double f = number(c_f, true) * f_scale;
    const double q = c_q < n_cols ? number(c_q, false) * q_scale
                                  : std::numeric_limits<double>::quiet_NaN();
    s.time_s = c_t < n_cols ? number(c_t, false) * t_scale : std::numeric_limits<double>::quiet_NaN();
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
  switch (options.thrust_sign) {
    case SignConvention::kAuto:
      log.thrust_negated = detail::detect_negated(cmds, thrust, "thrust", log.thrust_sign_note);
      break;
    case SignConvention::kAsLogged: log.thrust_sign_note = "kept as logged (option)"; break;
    case SignConvention::kNegated:
      log.thrust_negated = true;
      log.thrust_sign_note = "negated (option)";
      break;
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
    log.samples[i].thrust_N = log.thrust_negated ? -thrust[i] : thrust[i];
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
