// Needs C++ exceptions (offline code: thrust-stand CSV import); #errors without them.
// The CSV layer of the thrust-stand reader (gust/model/thrust_stand_csv.hpp), independent of
// what the columns mean: physical lines, the delimiter of a header line, quoted fields, and
// locale-independent numbers with an optional decimal comma.
#pragma once

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "gust/core/exceptions.hpp"

namespace gust {
namespace detail {

inline std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

/// Physical lines of `text` ('\r\n' and '\n' endings); line k is number k + 1.
inline std::vector<std::string_view> split_lines(std::string_view text) {
  std::vector<std::string_view> lines;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t nl = text.find('\n', pos);
    std::string_view line = text.substr(pos, nl == std::string_view::npos ? text.size() - pos : nl - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    if (nl == std::string_view::npos) break;
    pos = nl + 1;
  }
  return lines;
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

}  // namespace detail
}  // namespace gust
