// Internals of gust/io/ulog_reader.hpp (not a public API): the message loop of the ULog reader.
// Every read is bounds-checked against the message and the file, every iteration advances the
// position, so no input makes it read outside the buffer or loop forever. A message cut by an
// appended-data offset (the logger stopped inside it and data was appended after) is dropped
// and reading continues at the offset, as the format specifies.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace gust::io::detail {

constexpr std::uint8_t kUlogMagic[7] = {0x55, 0x4c, 0x6f, 0x67, 0x01, 0x12, 0x35};
constexpr std::uint8_t kUlogSyncMagic[8] = {0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12};
constexpr std::size_t kUlogHeaderSize = 16;
constexpr std::size_t kMaxWarnings = 100;

class UlogParser {
 public:
  UlogParser(const std::uint8_t* data, std::size_t size, const UlogOptions& opt, UlogFile& out)
      : d_(data), n_(size), opt_(opt), f_(out) {}

  void run() {
    if (!header()) return;
    std::size_t pos = kUlogHeaderSize;
    while (pos < n_) {
      const std::size_t limit = boundary(pos);
      if (limit - pos < 3 || pos + 3 + read_le<std::uint16_t>(d_ + pos) > limit) {
        if (limit == n_) {
          stop(UlogStatus::kTruncated, pos, "the file ends inside a message (" + std::to_string(n_ - pos) +
                                                " of its bytes present); the messages before it were read");
          return;
        }
        warn(pos, "message cut by the appended data at byte " + std::to_string(limit) + ": dropped");
        pos = limit;
        continue;
      }
      const std::uint16_t size = read_le<std::uint16_t>(d_ + pos);
      const std::uint8_t type = d_[pos + 2];
      const std::string why = message(type, d_ + pos + 3, size, pos);
      if (why.empty()) {
        pos += 3 + static_cast<std::size_t>(size);
        continue;
      }
      const std::size_t sync = opt_.resync ? find_sync(pos + 1) : n_;
      if (sync >= n_) {
        stop(UlogStatus::kCorrupt, pos, why + " (no sync marker after it: reading stopped)");
        return;
      }
      warn(pos, why + "; skipped to the sync marker at byte " + std::to_string(sync));
      ++f_.sync_count;
      pos = sync + sizeof kUlogSyncMagic;
    }
  }

 private:
  bool header() {
    const std::size_t m = std::min<std::size_t>(n_, sizeof kUlogMagic);
    if (std::memcmp(d_, kUlogMagic, m) != 0) {
      stop(UlogStatus::kNotUlog, 0, "the file does not start with the ULog magic bytes");
      return false;
    }
    if (n_ < kUlogHeaderSize) {
      stop(UlogStatus::kTruncated, 0, "the file ends inside the 16-byte header");
      return false;
    }
    f_.version = d_[7];
    f_.start_timestamp = read_le<std::uint64_t>(d_ + 8);
    return true;
  }

  // The end of the section holding pos: the next appended-data offset after it, or the file's end.
  std::size_t boundary(std::size_t pos) const {
    std::size_t b = n_;
    for (const std::size_t o : appended_)
      if (o > pos && o < b) b = o;
    return b;
  }

  std::size_t find_sync(std::size_t from) const {
    if (n_ < sizeof kUlogSyncMagic) return n_;
    for (std::size_t i = from; i + sizeof kUlogSyncMagic <= n_; ++i)
      if (d_[i] == kUlogSyncMagic[0] && std::memcmp(d_ + i, kUlogSyncMagic, sizeof kUlogSyncMagic) == 0) return i;
    return n_;
  }

  void stop(UlogStatus s, std::size_t at, std::string why) { f_.error = {s, at, std::move(why)}; }
  void warn(std::size_t at, std::string why) {
    ++f_.warning_count;
    if (f_.warnings.size() < kMaxWarnings) f_.warnings.push_back({UlogStatus::kCorrupt, at, std::move(why)});
  }

  // One message; an empty string when it was fine (or skipped with a warning), else why it is corrupt.
  std::string message(std::uint8_t type, const std::uint8_t* p, std::size_t n, std::size_t at) {
    switch (type) {
      case 'B': return flag_bits(p, n, at);
      case 'F': return format(p, n);
      case 'I': return info(p, n, 0, false);
      case 'M': return n < 1 ? std::string("multi-info message too short") : info(p + 1, n - 1, 3, p[0]);
      case 'P': return info(p, n, 1, false);
      case 'Q': return n < 1 ? std::string("default-parameter message too short") : info(p + 1, n - 1, 2, p[0]);
      case 'A': return add_logged(p, n, at);
      case 'R':
        if (n < 2) return "remove-logged message too short";
        by_id_.erase(read_le<std::uint16_t>(p));
        return {};
      case 'D': return data(p, n, at);
      case 'L':
      case 'C': {
        const std::size_t head = type == 'L' ? 9 : 11;
        if (n < head) return "logging message too short";
        UlogLogMessage m;
        m.level = p[0];
        m.tagged = type == 'C';
        if (m.tagged) m.tag = read_le<std::uint16_t>(p + 1);
        m.timestamp = read_le<std::uint64_t>(p + head - 8);
        m.text.assign(reinterpret_cast<const char*>(p + head), n - head);
        f_.logs.push_back(std::move(m));
        return {};
      }
      case 'S':
        if (n < sizeof kUlogSyncMagic || std::memcmp(p, kUlogSyncMagic, sizeof kUlogSyncMagic) != 0)
          return "sync message without the sync magic";
        ++f_.sync_count;
        return {};
      case 'O':
        if (n < 2) return "dropout message too short";
        f_.dropouts.push_back({at, last_timestamp_, read_le<std::uint16_t>(p)});
        return {};
      default:
        // Later versions of the format may add message types, which a reader is to skip; a
        // type byte that is not a letter is taken for corruption.
        if ((type >= 'A' && type <= 'Z') || (type >= 'a' && type <= 'z')) {
          warn(at, std::string("unknown message type '") + static_cast<char>(type) + "': skipped");
          return {};
        }
        return "invalid message type " + std::to_string(type);
    }
  }

  std::string flag_bits(const std::uint8_t* p, std::size_t n, std::size_t at) {
    if (at != kUlogHeaderSize) return "flag-bits message not right after the header";
    if (n < 40) return "flag-bits message too short";
    std::memcpy(f_.compat_flags, p, 8);
    std::memcpy(f_.incompat_flags, p + 8, 8);
    bool unknown = (f_.incompat_flags[0] & ~1u) != 0u;
    for (int i = 1; i < 8; ++i) unknown = unknown || f_.incompat_flags[i] != 0u;
    if (unknown) {
      // Not corruption: a newer logger's file this reader cannot interpret.
      stop(UlogStatus::kUnsupported, at, "incompatible flag bits this reader does not know");
      n_ = at;  // ends the loop
      return {};
    }
    for (int i = 0; i < 3; ++i) {
      f_.appended_offsets[i] = read_le<std::uint64_t>(p + 16 + 8 * i);
      const std::uint64_t o = f_.appended_offsets[i];
      if (o == 0) continue;
      if (!f_.has_appended_data() || o <= at + 3 + n || o > n_)
        warn(at, "appended-data offset " + std::to_string(o) + " ignored (flag not set or outside the file)");
      else
        appended_.push_back(static_cast<std::size_t>(o));
    }
    return {};
  }

  std::string format(const std::uint8_t* p, std::size_t n) {
    UlogFormat fmt;
    const std::string why = parse_format(reinterpret_cast<const char*>(p), n, &fmt);
    if (!why.empty()) return why;
    if (f_.format_index.count(fmt.name) != 0u) return "format " + fmt.name + " defined twice";
    f_.format_index[fmt.name] = static_cast<int>(f_.formats.size());
    f_.formats.push_back(std::move(fmt));
    return {};
  }

  // Info (kind 0), parameter (1), default parameter (2, `extra` = its default types) or
  // multi-info (3, `extra` = is_continued: the value continues the previous one of its key).
  std::string info(const std::uint8_t* p, std::size_t n, int kind, unsigned extra) {
    if (n < 1 || 1u + p[0] > n) return "key longer than its message";
    const std::string key(reinterpret_cast<const char*>(p + 1), p[0]);
    const std::size_t sp = key.find(' ');
    std::string tname;
    int array = 0;
    UlogType t = UlogType::kUint8;
    if (sp == std::string::npos || !split_type(key.substr(0, sp), &tname, &array) || !scalar_type(tname, &t))
      return "malformed key '" + key + "'";
    const std::string name = key.substr(sp + 1);
    const std::uint8_t* v = p + 1 + p[0];
    const std::size_t vn = n - 1 - p[0];
    UlogValue val;
    val.type = key.substr(0, sp);
    if (t == UlogType::kChar) {
      val.text.assign(reinterpret_cast<const char*>(v), vn);
    } else if (array == 0 && vn >= static_cast<std::size_t>(scalar_size(t))) {
      val.number = read_scalar(t, v);
      val.is_number = true;
    } else if (kind == 1 || kind == 2 || array == 0) {
      return "value of '" + name + "' shorter than its type";
    }
    if (kind == 1 || kind == 2) {
      if (!val.is_number) return "parameter '" + name + "' is not a number";
      if (kind == 2) {
        f_.default_parameters.push_back({static_cast<std::uint8_t>(extra), name, val.number});
      } else {
        if (seen_data_) f_.parameter_changes.push_back({last_timestamp_, {name, val.number}});
        f_.parameters[name] = val.number;
      }
    } else if (kind == 3) {
      auto& values = f_.multi_info[name];
      if (extra != 0u && !values.empty()) values.back().text += val.text;
      else values.push_back(val);
    } else {
      f_.info[name] = val;
    }
    return {};
  }

  std::string add_logged(const std::uint8_t* p, std::size_t n, std::size_t at) {
    if (n < 4) return "add-logged message too short";
    UlogSubscription s;
    s.multi_id = p[0];
    s.msg_id = read_le<std::uint16_t>(p + 1);
    s.name.assign(reinterpret_cast<const char*>(p + 3), n - 3);
    if (!valid_name(s.name)) return "add-logged message with an invalid topic name";
    const auto it = f_.format_index.find(s.name);
    if (it == f_.format_index.end() || !layout(f_.formats, f_.format_index, it->second, 0) ||
        f_.formats[static_cast<std::size_t>(it->second)].size <= 0) {
      warn(at, "topic " + s.name + " has no usable format definition: its data are skipped");
    } else {
      s.format = it->second;
      s.record_size = static_cast<std::size_t>(f_.formats[static_cast<std::size_t>(s.format)].size);
      for (const auto& fld : f_.formats[static_cast<std::size_t>(s.format)].fields)
        if (fld.name == "timestamp" && fld.type == UlogType::kUint64 && fld.array == 0) s.timestamp_offset = fld.offset;
    }
    for (std::size_t i = 0; i < f_.subscriptions.size(); ++i)
      if (f_.subscriptions[i].name == s.name && f_.subscriptions[i].multi_id == s.multi_id) {
        // The same instance subscribed again (a logger restart): its records continue.
        by_id_[s.msg_id] = i;
        return {};
      }
    by_id_[s.msg_id] = f_.subscriptions.size();
    f_.subscriptions.push_back(std::move(s));
    return {};
  }

  std::string data(const std::uint8_t* p, std::size_t n, std::size_t at) {
    if (n < 2) return "data message too short";
    const auto it = by_id_.find(read_le<std::uint16_t>(p));
    if (it == by_id_.end()) {
      warn(at, "data for msg_id " + std::to_string(read_le<std::uint16_t>(p)) + ", which no topic has: skipped");
      return {};
    }
    UlogSubscription& s = f_.subscriptions[it->second];
    if (s.format < 0) return {};  // warned at its subscription
    if (n - 2 != s.record_size) {
      warn(at, "data of " + s.name + " with " + std::to_string(n - 2) + " bytes, its format has " +
                   std::to_string(s.record_size) + ": skipped");
      return {};
    }
    s.data.insert(s.data.end(), p + 2, p + n);
    seen_data_ = true;
    if (s.timestamp_offset >= 0) last_timestamp_ = s.timestamp(s.count() - 1);
    return {};
  }

  const std::uint8_t* d_;
  std::size_t n_;
  UlogOptions opt_;
  UlogFile& f_;
  std::vector<std::size_t> appended_;
  std::map<std::uint16_t, std::size_t> by_id_;
  std::uint64_t last_timestamp_ = 0;
  bool seen_data_ = false;
};

}  // namespace gust::io::detail
