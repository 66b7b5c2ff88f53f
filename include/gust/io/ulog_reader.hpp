// A reader of PX4 ULog flight logs (the published ULog file format), gust's own: the header and
// its flag bits, format definitions (nested formats included), info and multi-info messages,
// parameters and default parameters, subscriptions with their multi-instance id, data, dropouts,
// logged strings, sync markers and appended data. Offline code, but written as run-time code is:
// no exceptions; parse_ulog() always returns what it could read, and UlogFile::error says why
// it stopped (kOk: the whole file), at which byte offset, in words. A log cut short (the usual
// end of a log written until the battery was unplugged) is kTruncated with everything before
// the partial message kept. A corrupt message is skipped by searching for the next sync marker
// (as the format intends) and noted in `warnings`; without one the reader stops there.
//
//   gust::io::UlogFile log = gust::io::read_ulog("flight.ulg");
//   if (!log.ok()) std::fprintf(stderr, "%s\n", log.error.describe().c_str());
//   const gust::io::UlogSubscription* s = log.find("vehicle_local_position");
//   gust::io::UlogLeaf x;
//   if (s && log.leaf(*s, "x", &x)) for (std::size_t i = 0; i < s->count(); ++i) log.value(*s, i, x);
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "gust/io/detail/ulog_format.hpp"

namespace gust::io {

enum class UlogStatus : std::uint8_t {
  kOk,
  kTruncated,      ///< the file ends inside a message (everything before it was read)
  kNotUlog,        ///< no ULog header
  kUnsupported,    ///< incompatible flag bits this reader does not know
  kCorrupt,        ///< a message that cannot be one, and no sync marker after it
  kReadError,      ///< the file could not be read
};

constexpr const char* to_string(UlogStatus s) noexcept {
  switch (s) {
    case UlogStatus::kOk: return "ok";
    case UlogStatus::kTruncated: return "truncated";
    case UlogStatus::kNotUlog: return "not a ULog file";
    case UlogStatus::kUnsupported: return "unsupported";
    case UlogStatus::kCorrupt: return "corrupt";
    case UlogStatus::kReadError: return "read error";
  }
  return "unknown";
}

struct UlogError {
  UlogStatus status = UlogStatus::kOk;
  std::uint64_t offset = 0;  ///< byte offset of the message (or header) concerned
  std::string message;
  std::string describe() const {
    return std::string(to_string(status)) + " at byte " + std::to_string(offset) + ": " + message;
  }
};

/// A value of an info, multi-info or parameter message.
struct UlogValue {
  std::string type;       ///< "int32_t", "char[12]", …
  std::string text;       ///< char arrays
  double number = 0.0;    ///< numeric scalars
  bool is_number = false;
};

struct UlogDefaultParameter {
  std::uint8_t default_types = 0;  ///< bit 0: system default, bit 1: default of the current configuration
  std::string name;
  double value = 0.0;
};

struct UlogDropout {
  std::uint64_t offset = 0;          ///< of the dropout message
  std::uint64_t after_timestamp = 0; ///< the last data timestamp before it [µs]
  std::uint16_t duration_ms = 0;
};

struct UlogLogMessage {
  std::uint8_t level = 0;  ///< '0'…'7' as in syslog (ASCII digits in PX4 logs)
  bool tagged = false;
  std::uint16_t tag = 0;
  std::uint64_t timestamp = 0;
  std::string text;
};

/// One add_logged_msg: a topic instance and its records, stored as the raw bytes of the file.
struct UlogSubscription {
  std::string name;
  std::uint8_t multi_id = 0;
  std::uint16_t msg_id = 0;
  int format = -1;
  std::size_t record_size = 0;
  int timestamp_offset = -1;  ///< of the uint64_t "timestamp" field, -1 without one
  std::vector<std::uint8_t> data;
  std::size_t count() const noexcept { return record_size == 0 ? 0 : data.size() / record_size; }
  /// Record i's timestamp [µs] (0 without a timestamp field).
  std::uint64_t timestamp(std::size_t i) const noexcept {
    if (timestamp_offset < 0) return 0;
    return detail::read_le<std::uint64_t>(data.data() + i * record_size + static_cast<std::size_t>(timestamp_offset));
  }
};

/// A scalar inside a record: its type and byte offset (UlogFile::leaf()).
struct UlogLeaf {
  UlogType type = UlogType::kUint8;
  int offset = 0;
};

struct UlogOptions {
  bool resync = true;  ///< on a corrupt message, continue after the next sync marker
};

class UlogFile {
 public:
  std::uint8_t version = 0;
  std::uint64_t start_timestamp = 0;  ///< [µs]
  std::uint8_t compat_flags[8] = {};
  std::uint8_t incompat_flags[8] = {};
  std::uint64_t appended_offsets[3] = {};
  std::map<std::string, UlogValue> info;
  std::map<std::string, std::vector<UlogValue>> multi_info;  ///< continued values appended in order
  std::map<std::string, double> parameters;                 ///< the last value of each (changes overwrite)
  std::vector<std::pair<std::uint64_t, std::pair<std::string, double>>> parameter_changes;  ///< after the first data
  std::vector<UlogDefaultParameter> default_parameters;
  std::vector<UlogFormat> formats;
  std::map<std::string, int> format_index;
  std::vector<UlogSubscription> subscriptions;
  std::vector<UlogDropout> dropouts;
  std::vector<UlogLogMessage> logs;
  std::size_t sync_count = 0;
  std::vector<UlogError> warnings;  ///< skipped messages (status kCorrupt), each with its offset (the first 100)
  std::size_t warning_count = 0;    ///< all of them
  UlogError error;                  ///< why reading stopped; kOk: at the end of the file

  bool ok() const noexcept { return error.status == UlogStatus::kOk; }
  /// Readable: the header was, whatever happened later (a truncated log is still usable).
  bool usable() const noexcept {
    return error.status == UlogStatus::kOk || error.status == UlogStatus::kTruncated ||
           error.status == UlogStatus::kCorrupt;
  }
  bool has_default_parameters() const noexcept { return (compat_flags[0] & 1u) != 0u; }
  bool has_appended_data() const noexcept { return (incompat_flags[0] & 1u) != 0u; }

  /// The subscription of `topic` with `multi_id`, nullptr if the log has none.
  const UlogSubscription* find(const std::string& topic, int multi_id = 0) const {
    for (const auto& s : subscriptions)
      if (s.name == topic && s.multi_id == multi_id) return &s;
    return nullptr;
  }
  /// All instances of `topic`, in order of multi_id.
  std::vector<const UlogSubscription*> instances(const std::string& topic) const {
    std::vector<const UlogSubscription*> v;
    for (int id = 0; id < 256; ++id)
      if (const UlogSubscription* s = find(topic, id)) v.push_back(s);
    return v;
  }
  bool has_field(const std::string& topic, const std::string& path) const {
    const UlogSubscription* s = find(topic);
    UlogLeaf l;
    return s != nullptr && leaf(*s, path, &l);
  }

  /// Resolves a path like "x", "q[2]" or "esc[1].esc_rpm" (nested formats) to a scalar.
  bool leaf(const UlogSubscription& s, const std::string& path, UlogLeaf* out) const {
    if (s.format < 0) return false;
    int fmt = s.format, offset = 0;
    std::size_t begin = 0;
    while (true) {
      const std::size_t dot = path.find('.', begin);
      std::string seg = path.substr(begin, dot == std::string::npos ? std::string::npos : dot - begin);
      int index = -1;
      const std::size_t lb = seg.find('[');
      if (lb != std::string::npos) {
        // "name[k]": at least one digit between the brackets, nothing after them.
        if (seg.back() != ']' || lb == 0 || lb + 2 >= seg.size()) return false;
        index = 0;
        for (std::size_t i = lb + 1; i + 1 < seg.size(); ++i) {
          if (seg[i] < '0' || seg[i] > '9' || index > 100000) return false;
          index = index * 10 + (seg[i] - '0');
        }
        seg = seg.substr(0, lb);
      }
      const UlogField* f = nullptr;
      for (const auto& c : formats[static_cast<std::size_t>(fmt)].fields)
        if (c.name == seg) f = &c;
      if (f == nullptr || (index >= 0 && index >= f->array) || (index < 0 && f->array > 0))
        return false;
      offset += f->offset + (index > 0 ? index * f->element_size : 0);
      if (dot == std::string::npos) {
        if (f->type == UlogType::kNested) return false;
        out->type = f->type;
        out->offset = offset;
        return true;
      }
      if (f->type != UlogType::kNested) return false;
      fmt = f->nested;
      begin = dot + 1;
    }
  }
  /// The value of `l` in record i of s, as a double.
  double value(const UlogSubscription& s, std::size_t i, const UlogLeaf& l) const noexcept {
    return detail::read_scalar(l.type, s.data.data() + i * s.record_size + static_cast<std::size_t>(l.offset));
  }
  /// A parameter's value, or `fallback` when the log has none.
  double parameter(const std::string& name, double fallback) const {
    const auto it = parameters.find(name);
    return it == parameters.end() ? fallback : it->second;
  }
};

}  // namespace gust::io

#include "gust/io/detail/ulog_parse.hpp"

namespace gust::io {

/// Parses a whole ULog file held in memory.
inline UlogFile parse_ulog(const std::uint8_t* data, std::size_t size, const UlogOptions& options = {}) {
  UlogFile f;
  detail::UlogParser(data, size, options, f).run();
  return f;
}

/// Reads and parses a .ulg file (kReadError when it cannot be read).
inline UlogFile read_ulog(const std::string& path, const UlogOptions& options = {}) {
  std::vector<std::uint8_t> bytes;
  std::FILE* fp = std::fopen(path.c_str(), "rb");
  UlogFile f;
  if (fp == nullptr) {
    f.error = {UlogStatus::kReadError, 0, "cannot open '" + path + "'"};
    return f;
  }
  std::uint8_t buf[65536];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, fp)) > 0) bytes.insert(bytes.end(), buf, buf + n);
  const bool bad = std::ferror(fp) != 0;
  std::fclose(fp);
  if (bad) {
    f.error = {UlogStatus::kReadError, bytes.size(), "error reading '" + path + "'"};
    return f;
  }
  return parse_ulog(bytes.data(), bytes.size(), options);
}

}  // namespace gust::io
