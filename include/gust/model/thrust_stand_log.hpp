// Needs C++ exceptions (offline code: thrust-stand CSV import); #errors without them.
// What the thrust-stand CSV reader (gust/model/thrust_stand_csv.hpp) takes and returns: its
// options, the log it reads (samples plus everything it detected and decided, with a
// human-readable summary) and the error it throws, which names the 1-based line and column.
#pragma once

#include <cstddef>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>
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
/// How a column's sign was logged. Thrust: kAuto and kAsLogged keep it, kNegated negates it;
/// in every case a thrust that then falls with the command is refused (ThrustStandCsvError),
/// never flipped on a guess. Torque (whose sign follows the spin direction): kAuto negates a
/// torque that falls with the command.
enum class SignConvention : std::uint8_t {
  kAuto,      ///< Thrust: as logged, checked. Torque: decided from the data.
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

}  // namespace gust
