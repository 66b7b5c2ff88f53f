// Needs C++ exceptions (offline code: rotor-map files); #errors without them.
// Text serialization of a RotorMap (gust/model/rotor_map.hpp), written by the
// gust_fit_rotor_map example and read back by flight code and tests, plus a C++ initializer
// to paste into code. Offline code: strings and exceptions are fine.
//
// Format (UTF-8 text, one record per line, ',' separated; '#' starts a comment line):
//   gust_rotor_map,1                  magic and format version (first record)
//   voltage_range,<V_min>,<V_max>     [V]
//   a,<a0>,<a1>,<a2>                  thrust f(u,V) = Σ_j (a_j + b_j V) u^j     [N]
//   b,<b0>,<b1>,<b2>                                                           [N/V]
//   c,<c0>,<c1>,<c2>                  drag torque η(u,V) = Σ_j (c_j + d_j V) u^j [N·m]
//   d,<d0>,<d1>,<d2>                                                           [N·m/V]
// or, instead of c and d, for a map without a torque model (RotorMap::torque_known false):
//   torque,unknown
// (a reader that predates it fails on the unknown record rather than reading zeros).
// Numbers are written with max_digits10 digits, so a write/read round trip is exact.
#pragma once

#include <charconv>
#include <cstddef>
#include <iomanip>
#include <istream>
#include <limits>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "gust/core/exceptions.hpp"
#include "gust/model/rotor_map.hpp"

namespace gust {

/// Writes `map` in the format above; `comment` lines (if any) are written as '#' lines.
template <typename Scalar>
void write_rotor_map(std::ostream& out, const RotorMap<Scalar>& map,
                     const std::vector<std::string>& comment = {}) {
  const auto old_precision = out.precision();
  out << "# gust rotor map: f(u,V) = sum_j (a_j + b_j V) u^j [N], "
         "eta(u,V) = sum_j (c_j + d_j V) u^j [N m], u in [0, 1]\n";
  for (const std::string& line : comment) out << "# " << line << "\n";
  out << std::setprecision(std::numeric_limits<double>::max_digits10);
  out << "gust_rotor_map,1\n";
  out << "voltage_range," << static_cast<double>(map.voltage_min) << ","
      << static_cast<double>(map.voltage_max) << "\n";
  const std::pair<const char*, const Vec3<Scalar>*> rows[] = {
      {"a", &map.a}, {"b", &map.b}, {"c", &map.c}, {"d", &map.d}};
  for (const auto& row : rows) {
    if (!map.torque_known && (row.second == &map.c || row.second == &map.d)) continue;
    out << row.first << "," << static_cast<double>((*row.second)(0)) << ","
        << static_cast<double>((*row.second)(1)) << "," << static_cast<double>((*row.second)(2))
        << "\n";
  }
  if (!map.torque_known) out << "torque,unknown\n";
  out.precision(old_precision);
}

/// Reads a map written by write_rotor_map. Throws std::runtime_error naming the source and
/// line on malformed input; the map is not validated (call validate()).
inline RotorMap<double> read_rotor_map(std::istream& in, const std::string& source = "<input>") {
  RotorMap<double> map;
  bool seen_magic = false, seen_v = false, seen[4] = {false, false, false, false};
  bool seen_unknown_torque = false;
  std::string line;
  std::size_t line_no = 0;
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(source + ":" + std::to_string(line_no) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    std::vector<std::string> f;
    std::stringstream ss(line.substr(first));
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    auto num = [&](std::size_t i) {
      const std::string& s = f[i];
      const std::size_t b = s.find_first_not_of(" \t");
      const std::size_t e = s.find_last_not_of(" \t");
      double x = 0;
      const char* p0 = b == std::string::npos ? s.data() : s.data() + b;
      const char* p1 = b == std::string::npos ? s.data() : s.data() + e + 1;
      const auto r = std::from_chars(p0, p1, x);
      if (r.ec != std::errc() || r.ptr != p1 || p0 == p1)
        fail("field " + std::to_string(i + 1) + " is not a number: '" + s + "'");
      return x;
    };
    if (!seen_magic) {
      if (f.size() != 2 || f[0] != "gust_rotor_map") fail("expected 'gust_rotor_map,1'");
      if (num(1) != 1.0) fail("unsupported rotor map format version '" + f[1] + "'");
      seen_magic = true;
      continue;
    }
    if (f[0] == "voltage_range") {
      if (f.size() != 3) fail("voltage_range needs 2 values");
      map.voltage_min = num(1);
      map.voltage_max = num(2);
      seen_v = true;
      continue;
    }
    if (f[0] == "torque") {
      if (f.size() != 2 || f[1] != "unknown") fail("expected 'torque,unknown'");
      seen_unknown_torque = true;
      continue;
    }
    const char* keys[] = {"a", "b", "c", "d"};
    Vec3<double>* dest[] = {&map.a, &map.b, &map.c, &map.d};
    bool known = false;
    for (int k = 0; k < 4; ++k) {
      if (f[0] != keys[k]) continue;
      if (f.size() != 4) fail(std::string(keys[k]) + " needs 3 values");
      // Parse before assigning: an exception inside an Eigen comma initializer would
      // leave it unfinished (an assertion failure in debug builds).
      const double x0 = num(1), x1 = num(2), x2 = num(3);
      *dest[k] << x0, x1, x2;
      seen[k] = true;
      known = true;
    }
    if (!known) fail("unknown record '" + f[0] + "'");
  }
  ++line_no;
  if (!seen_magic) fail("not a gust rotor map (no 'gust_rotor_map,1' record)");
  if (!seen_v) fail("missing record 'voltage_range'");
  if (seen_unknown_torque && (seen[2] || seen[3]))
    fail("'torque,unknown' contradicts the torque record '" + std::string(seen[2] ? "c" : "d") + "'");
  for (int k = 0; k < (seen_unknown_torque ? 2 : 4); ++k)
    if (!seen[k]) fail(std::string("missing record '") + "abcd"[k] + "'");
  map.torque_known = !seen_unknown_torque;
  return map;
}

/// A C++ snippet that rebuilds `map` (for pasting into a vehicle preset).
template <typename Scalar>
std::string rotor_map_cpp_initializer(const RotorMap<Scalar>& map, const std::string& name = "map") {
  std::ostringstream os;
  os << std::setprecision(std::numeric_limits<double>::max_digits10);
  os << "gust::RotorMap<double> " << name << ";\n";
  const std::pair<const char*, const Vec3<Scalar>*> rows[] = {
      {"a", &map.a}, {"b", &map.b}, {"c", &map.c}, {"d", &map.d}};
  for (const auto& row : rows) {
    if (!map.torque_known && (row.second == &map.c || row.second == &map.d)) continue;
    os << name << "." << row.first << " << " << static_cast<double>((*row.second)(0)) << ", "
       << static_cast<double>((*row.second)(1)) << ", " << static_cast<double>((*row.second)(2))
       << ";\n";
  }
  if (!map.torque_known) os << name << ".torque_known = false;\n";
  os << name << ".voltage_min = " << static_cast<double>(map.voltage_min) << ";\n";
  os << name << ".voltage_max = " << static_cast<double>(map.voltage_max) << ";\n";
  return os.str();
}

}  // namespace gust
