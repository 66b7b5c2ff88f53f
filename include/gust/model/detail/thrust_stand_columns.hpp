// Needs C++ exceptions (offline code: thrust-stand CSV import); #errors without them.
// Column detection of the thrust-stand reader (gust/model/thrust_stand_csv.hpp): the header
// line (or its absence, for a headerless plain file), the role of each column from its folded
// name, the required columns, and each column's unit and scale to SI.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "gust/core/exceptions.hpp"
#include "gust/model/detail/csv_tokenizer.hpp"
#include "gust/model/detail/thrust_stand_units.hpp"
#include "gust/model/thrust_stand_log.hpp"

namespace gust {
namespace detail {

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

/// Where each quantity is and how to scale it (column index n_cols when absent).
struct ColumnLayout {
  std::size_t header_index = 0;  ///< 0-based line of the header (of the first row if none).
  std::size_t first_data = 0;    ///< 0-based line of the first data row.
  std::size_t n_cols = 0;
  std::size_t command = 0, voltage = 0, thrust = 0, torque = 0, time = 0;
  std::vector<std::string> names;  ///< Column names as written (for messages).
  bool decimal_comma_possible = false;
  double thrust_scale = 1.0, torque_scale = 1.0, voltage_scale = 1.0, time_scale = 1.0;
  CommandUnit command_unit = CommandUnit::kAuto;  ///< From the header, else the option.
  bool has(std::size_t column) const noexcept { return column < n_cols; }
};

/// Reads the header (the first non-blank line) into a layout; records the delimiter, format,
/// units and column names in `log`. Throws ThrustStandCsvError naming line and column.
inline ColumnLayout read_header(const std::vector<std::string_view>& lines, const ThrustStandCsvOptions& options,
                                const std::string& source, ThrustStandLog& log) {
  ColumnLayout layout;
  std::size_t header_idx = 0;
  while (header_idx < lines.size() && trim(lines[header_idx]).empty()) ++header_idx;
  if (header_idx >= lines.size())
    throw ThrustStandCsvError(source, 1, 0, "empty file: no header and no data");
  layout.header_index = header_idx;

  const std::string_view header_line = lines[header_idx];
  log.delimiter = detect_delimiter(header_line);
  std::vector<std::string> fields;
  std::size_t bad_field = 0;
  if (!split_csv_line(header_line, log.delimiter, fields, bad_field))
    throw ThrustStandCsvError(source, header_idx + 1, bad_field, "unterminated quote");

  // A first line made only of numbers is a headerless plain file: command, voltage, thrust[, torque].
  const bool decimal_comma_possible = log.delimiter != ',';
  layout.decimal_comma_possible = decimal_comma_possible;
  bool all_numeric = !fields.empty();
  for (const std::string& f : fields) {
    double x;
    all_numeric = all_numeric && parse_number(f, decimal_comma_possible, x);
  }
  const std::size_t n_cols = fields.size();
  layout.n_cols = n_cols;
  std::vector<Role> roles(n_cols, Role::kNone);
  std::vector<std::string> units(n_cols);
  std::vector<std::string>& names = layout.names;
  names.assign(n_cols, std::string());
  layout.first_data = header_idx + 1;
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
    const Role order[] = {Role::kCommand, Role::kVoltage, Role::kThrust, Role::kTorque};
    const char* plain_names[] = {"command", "voltage", "thrust", "torque"};
    for (std::size_t i = 0; i < n_cols; ++i) {
      roles[i] = order[i];
      names[i] = plain_names[i];
    }
    layout.first_data = header_idx;
  } else {
    for (std::size_t i = 0; i < n_cols; ++i) {
      const HeaderCell cell = parse_header_cell(fields[i]);
      names[i] = fields[i];
      units[i] = cell.unit;
      const Role r = role_of(cell.name);
      if (r == Role::kNone) continue;
      for (std::size_t j = 0; j < i; ++j)
        if (roles[j] == r)
          throw ThrustStandCsvError(source, header_idx + 1, i + 1,
                                    std::string("second ") + role_name(r) + " column '" + fields[i] +
                                        "' (first is column " + std::to_string(j + 1) + " '" + fields[j] + "')");
      roles[i] = r;
    }
    const auto esc_it = std::find(roles.begin(), roles.end(), Role::kCommand);
    const bool rcb = esc_it != roles.end() &&
                     parse_header_cell(fields[static_cast<std::size_t>(esc_it - roles.begin())]).name.rfind("esc", 0) == 0;
    log.format = rcb ? CsvFormat::kRcbenchmark : CsvFormat::kPlain;
    if (options.format == CsvFormat::kRcbenchmark && !rcb)
      throw ThrustStandCsvError(source, header_idx + 1, 0,
                                "not an RCbenchmark header: no 'ESC signal (µs)' column");
    if (options.format == CsvFormat::kPlain) log.format = CsvFormat::kPlain;
  }

  // Required columns and unit checks.
  auto column_of = [&](Role r) -> std::size_t {
    for (std::size_t i = 0; i < n_cols; ++i)
      if (roles[i] == r) return i;
    return n_cols;
  };
  const std::size_t c_cmd = layout.command = column_of(Role::kCommand);
  const std::size_t c_v = layout.voltage = column_of(Role::kVoltage);
  const std::size_t c_f = layout.thrust = column_of(Role::kThrust);
  const std::size_t c_q = layout.torque = column_of(Role::kTorque);
  const std::size_t c_t = layout.time = column_of(Role::kTime);
  for (const auto& req : {std::make_pair(c_cmd, "command ('ESC signal (µs)' or 'command')"),
                          std::make_pair(c_v, "voltage ('Voltage (V)' or 'voltage')"),
                          std::make_pair(c_f, "thrust ('Thrust (N)', 'Thrust (gf)' or 'thrust')")}) {
    if (req.first == n_cols) {
      std::string have;
      for (std::size_t i = 0; i < n_cols; ++i) have += (i ? ", '" : "'") + fields[i] + "'";
      throw ThrustStandCsvError(source, header_idx + 1, 0,
                                std::string("missing required column: ") + req.second + "; the header has " + have);
    }
  }
  auto unit_error = [&](std::size_t col, const std::string& what) {
    throw ThrustStandCsvError(source, header_idx + 1, col + 1,
                              "unsupported unit '" + units[col] + "' in column '" + names[col] + "' (" + what + ")");
  };
  if (!thrust_scale(units[c_f], layout.thrust_scale)) unit_error(c_f, "use N, gf, kgf, lbf or ozf");
  if (!units[c_f].empty()) log.thrust_unit = raw_unit(fields[c_f]);
  if (c_q < n_cols) {
    if (!torque_scale(units[c_q], layout.torque_scale)) unit_error(c_q, "use N·m, N·mm, kgf·m, lbf·ft or ozf·in");
    if (!units[c_q].empty()) log.torque_unit = raw_unit(fields[c_q]);
  }
  if (!voltage_scale(units[c_v], layout.voltage_scale)) unit_error(c_v, "use V or mV");
  if (c_t < n_cols && !time_scale(units[c_t], layout.time_scale)) unit_error(c_t, "use s or ms");
  if (!command_unit_of(units[c_cmd], options.command_unit, layout.command_unit))
    unit_error(c_cmd, "use µs or %, or no unit");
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
  return layout;
}

}  // namespace detail
}  // namespace gust
