// Internals of gust/io/ulog_reader.hpp (not a public API): the ULog scalar types, the parsing of
// a format definition ("name:type field;type[n] field;…") into fields, the layout of a format
// whose fields may themselves be formats (resolved recursively, with a depth limit and cycle
// detection, since a corrupt file may define a format that contains itself), and little-endian
// reads that never leave the buffer. Follows the published PX4 ULog file format.
#pragma once

#include <cctype>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

namespace gust::io {

enum class UlogType : std::uint8_t {
  kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kInt64, kUint64, kFloat, kDouble, kBool, kChar,
  kNested,  ///< another format
};

struct UlogField {
  std::string name;
  std::string type_name;  ///< as written, without the array suffix ("float", "esc_report")
  UlogType type = UlogType::kUint8;
  int array = 0;        ///< 0: a scalar; n: an array of n elements
  int offset = 0;       ///< byte offset in the record (set by the layout)
  int element_size = 0; ///< bytes of one element (set by the layout)
  int nested = -1;      ///< index of the nested format (kNested)
};

struct UlogFormat {
  std::string name;
  std::vector<UlogField> fields;
  int size = -1;  ///< bytes of a record; -1 until laid out, -2 when it cannot be
};

namespace detail {

// Limits that keep a corrupt file from asking for absurd work: a message is at most 65535
// bytes, so no record of a loggable format is larger.
constexpr int kMaxNesting = 16;
constexpr int kMaxRecordSize = 65535;

inline int scalar_size(UlogType t) noexcept {
  switch (t) {
    case UlogType::kInt8: case UlogType::kUint8: case UlogType::kBool: case UlogType::kChar: return 1;
    case UlogType::kInt16: case UlogType::kUint16: return 2;
    case UlogType::kInt32: case UlogType::kUint32: case UlogType::kFloat: return 4;
    case UlogType::kInt64: case UlogType::kUint64: case UlogType::kDouble: return 8;
    case UlogType::kNested: return 0;
  }
  return 0;
}

inline bool scalar_type(const std::string& s, UlogType* t) noexcept {
  static const char* const names[] = {"int8_t", "uint8_t", "int16_t", "uint16_t", "int32_t", "uint32_t",
                                      "int64_t", "uint64_t", "float", "double", "bool", "char"};
  for (int i = 0; i < 12; ++i)
    if (s == names[i]) {
      *t = static_cast<UlogType>(i);
      return true;
    }
  return false;
}

inline bool valid_name(const std::string& s) noexcept {
  if (s.empty() || s.size() > 255) return false;
  for (const char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '/')) return false;
  return true;
}

/// "type" or "type[n]" into the type name and n (0 for a scalar); false when malformed.
inline bool split_type(const std::string& s, std::string* name, int* array) noexcept {
  const std::size_t lb = s.find('[');
  *array = 0;
  if (lb == std::string::npos) {
    *name = s;
    return valid_name(s);
  }
  if (s.back() != ']' || lb == 0 || lb + 2 >= s.size()) return false;
  *name = s.substr(0, lb);
  long n = 0;
  for (std::size_t i = lb + 1; i + 1 < s.size(); ++i) {
    if (s[i] < '0' || s[i] > '9') return false;
    n = n * 10 + (s[i] - '0');
    if (n > kMaxRecordSize) return false;
  }
  if (n < 1) return false;
  *array = static_cast<int>(n);
  return valid_name(*name);
}

/// Parses "name:type field;…" (a trailing ';' optional); an empty string on success, else why not.
inline std::string parse_format(const char* text, std::size_t n, UlogFormat* out) {
  const std::string s(text, n);
  const std::size_t colon = s.find(':');
  if (colon == std::string::npos) return "format definition without ':'";
  out->name = s.substr(0, colon);
  if (!valid_name(out->name)) return "format name '" + out->name + "' is not a name";
  std::size_t begin = colon + 1;
  while (begin < s.size()) {
    std::size_t end = s.find(';', begin);
    if (end == std::string::npos) end = s.size();
    const std::string item = s.substr(begin, end - begin);
    begin = end + 1;
    if (item.empty()) continue;
    const std::size_t sp = item.find(' ');
    if (sp == std::string::npos) return "field '" + item + "' of format " + out->name + " has no type";
    UlogField f;
    f.name = item.substr(sp + 1);
    if (!split_type(item.substr(0, sp), &f.type_name, &f.array) || !valid_name(f.name))
      return "field '" + item + "' of format " + out->name + " is malformed";
    if (!scalar_type(f.type_name, &f.type)) f.type = UlogType::kNested;
    // A field is found by its name (UlogFile::leaf), so a name may appear once.
    for (const UlogField& g : out->fields)
      if (g.name == f.name) return "field '" + f.name + "' of format " + out->name + " is defined twice";
    out->fields.push_back(f);
  }
  if (out->fields.empty()) return "format " + out->name + " has no fields";
  return std::string();
}

/// Lays out formats[i] (and the formats it nests); false when a nested format is unknown,
/// nests itself, nests deeper than kMaxNesting or the record exceeds kMaxRecordSize.
inline bool layout(std::vector<UlogFormat>& formats, const std::map<std::string, int>& index, int i, int depth) {
  UlogFormat& f = formats[static_cast<std::size_t>(i)];
  if (f.size >= 0) return true;
  if (f.size == -2 || f.size == -3 || depth > kMaxNesting) return false;  // -3: being laid out (a cycle)
  f.size = -3;
  long offset = 0;
  for (std::size_t k = 0; k < formats[static_cast<std::size_t>(i)].fields.size(); ++k) {
    UlogField& fld = formats[static_cast<std::size_t>(i)].fields[k];
    int es = scalar_size(fld.type);
    if (fld.type == UlogType::kNested) {
      const auto it = index.find(fld.type_name);
      if (it == index.end() || !layout(formats, index, it->second, depth + 1)) {
        formats[static_cast<std::size_t>(i)].size = -2;
        return false;
      }
      fld.nested = it->second;
      es = formats[static_cast<std::size_t>(it->second)].size;
    }
    fld.offset = static_cast<int>(offset);
    fld.element_size = es;
    offset += static_cast<long>(es) * (fld.array > 0 ? fld.array : 1);
    if (offset > kMaxRecordSize) {
      formats[static_cast<std::size_t>(i)].size = -2;
      return false;
    }
  }
  formats[static_cast<std::size_t>(i)].size = static_cast<int>(offset);
  return true;
}

template <typename T>
T read_le(const std::uint8_t* p) noexcept {
  // The format is little-endian, as are the machines gust runs on; memcpy avoids misaligned reads.
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

/// The scalar of type t at p as a double (char and bool as their byte value).
inline double read_scalar(UlogType t, const std::uint8_t* p) noexcept {
  switch (t) {
    case UlogType::kInt8: return static_cast<double>(read_le<std::int8_t>(p));
    case UlogType::kUint8: case UlogType::kBool: case UlogType::kChar: return static_cast<double>(p[0]);
    case UlogType::kInt16: return static_cast<double>(read_le<std::int16_t>(p));
    case UlogType::kUint16: return static_cast<double>(read_le<std::uint16_t>(p));
    case UlogType::kInt32: return static_cast<double>(read_le<std::int32_t>(p));
    case UlogType::kUint32: return static_cast<double>(read_le<std::uint32_t>(p));
    case UlogType::kInt64: return static_cast<double>(read_le<std::int64_t>(p));
    case UlogType::kUint64: return static_cast<double>(read_le<std::uint64_t>(p));
    case UlogType::kFloat: return static_cast<double>(read_le<float>(p));
    case UlogType::kDouble: return read_le<double>(p);
    case UlogType::kNested: return 0.0;
  }
  return 0.0;
}

}  // namespace detail
}  // namespace gust::io
