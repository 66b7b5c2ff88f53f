// A ULog writer for the tests: builds a log in memory message by message, following the
// published PX4 ULog format, so that the reader (gust/io/ulog_reader.hpp) and gust_replay can be
// tested on files whose every byte is known — multi-instance topics, dropouts, appended data, a
// truncated tail. It records where each message starts, which the truncation tests need.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace gust_test {

/// The payload of one data record, field by field (little-endian, no padding added).
class UlogRecord {
 public:
  template <typename T>
  UlogRecord& put(T v) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    bytes.insert(bytes.end(), b, b + sizeof(T));
    return *this;
  }
  UlogRecord& u64(std::uint64_t v) { return put(v); }
  UlogRecord& f32(float v) { return put(v); }
  UlogRecord& f64(double v) { return put(v); }
  UlogRecord& i32(std::int32_t v) { return put(v); }
  UlogRecord& u8(std::uint8_t v) { return put(v); }
  UlogRecord& zeros(std::size_t n) {
    bytes.insert(bytes.end(), n, 0);
    return *this;
  }
  std::vector<std::uint8_t> bytes;
};

class UlogWriter {
 public:
  /// Writes the header and, as the format requires right after it, the flag bits.
  explicit UlogWriter(std::uint64_t start_us = 0, bool default_params_flag = false, std::uint8_t version = 1) {
    const std::uint8_t magic[7] = {0x55, 0x4c, 0x6f, 0x67, 0x01, 0x12, 0x35};
    bytes.insert(bytes.end(), magic, magic + 7);
    bytes.push_back(version);
    put(start_us);
    std::vector<std::uint8_t> flags(40, 0);
    if (default_params_flag) flags[0] = 1;
    message('B', flags);
    flag_bits_at = starts.back();
  }

  void format(const std::string& def) { message('F', std::vector<std::uint8_t>(def.begin(), def.end())); }
  void info(const std::string& key, const std::string& text) {
    keyed('I', "char[" + std::to_string(text.size()) + "] " + key, text.data(), text.size(), {});
  }
  void info_u32(const std::string& key, std::uint32_t v) { keyed('I', "uint32_t " + key, &v, 4, {}); }
  void multi_info(const std::string& key, const std::string& text, bool continued) {
    keyed('M', "char[" + std::to_string(text.size()) + "] " + key, text.data(), text.size(), {static_cast<std::uint8_t>(continued ? 1 : 0)});
  }
  void param_float(const std::string& name, float v) { keyed('P', "float " + name, &v, 4, {}); }
  void param_int(const std::string& name, std::int32_t v) { keyed('P', "int32_t " + name, &v, 4, {}); }
  void default_param_float(const std::string& name, float v, std::uint8_t types) {
    keyed('Q', "float " + name, &v, 4, {types});
  }
  void add_logged(std::uint8_t multi_id, std::uint16_t msg_id, const std::string& topic) {
    std::vector<std::uint8_t> p{multi_id};
    append(p, msg_id);
    p.insert(p.end(), topic.begin(), topic.end());
    message('A', p);
  }
  void remove_logged(std::uint16_t msg_id) {
    std::vector<std::uint8_t> p;
    append(p, msg_id);
    message('R', p);
  }
  void data(std::uint16_t msg_id, const UlogRecord& r) {
    std::vector<std::uint8_t> p;
    append(p, msg_id);
    p.insert(p.end(), r.bytes.begin(), r.bytes.end());
    message('D', p);
  }
  void dropout(std::uint16_t ms) {
    std::vector<std::uint8_t> p;
    append(p, ms);
    message('O', p);
  }
  void log(char level, std::uint64_t t_us, const std::string& text) {
    std::vector<std::uint8_t> p{static_cast<std::uint8_t>(level)};
    append(p, t_us);
    p.insert(p.end(), text.begin(), text.end());
    message('L', p);
  }
  void tagged_log(char level, std::uint16_t tag, std::uint64_t t_us, const std::string& text) {
    std::vector<std::uint8_t> p{static_cast<std::uint8_t>(level)};
    append(p, tag);
    append(p, t_us);
    p.insert(p.end(), text.begin(), text.end());
    message('C', p);
  }
  void sync() { message('S', std::vector<std::uint8_t>{0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12}); }
  void raw(std::uint8_t type, const std::vector<std::uint8_t>& payload) { message(type, payload); }

  /// Marks the data from here on as appended (sets the flag bit and the first free offset):
  /// what a logger does when it appends to a file that may end inside a message.
  void mark_appended() {
    const std::size_t flags = flag_bits_at + 3;
    bytes[flags + 8] |= 1u;
    for (int i = 0; i < 3; ++i) {
      std::uint64_t o = 0;
      std::memcpy(&o, &bytes[flags + 16 + 8 * static_cast<std::size_t>(i)], 8);
      if (o != 0) continue;
      o = bytes.size();
      std::memcpy(&bytes[flags + 16 + 8 * static_cast<std::size_t>(i)], &o, 8);
      return;
    }
  }

  bool save(const std::string& path, std::size_t length = static_cast<std::size_t>(-1)) const {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (f == nullptr) return false;
    const std::size_t n = length < bytes.size() ? length : bytes.size();
    const bool ok = std::fwrite(bytes.data(), 1, n, f) == n;
    return std::fclose(f) == 0 && ok;
  }

  std::vector<std::uint8_t> bytes;
  std::vector<std::size_t> starts;  ///< offset of every message
  std::size_t flag_bits_at = 0;

 private:
  template <typename T>
  static void append(std::vector<std::uint8_t>& v, T x) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &x, sizeof(T));
    v.insert(v.end(), b, b + sizeof(T));
  }
  template <typename T>
  void put(T x) {
    append(bytes, x);
  }
  void keyed(std::uint8_t type, const std::string& key, const void* value, std::size_t n,
             const std::vector<std::uint8_t>& prefix) {
    std::vector<std::uint8_t> p(prefix);
    p.push_back(static_cast<std::uint8_t>(key.size()));
    p.insert(p.end(), key.begin(), key.end());
    const auto* v = static_cast<const std::uint8_t*>(value);
    p.insert(p.end(), v, v + n);
    message(type, p);
  }
  void message(std::uint8_t type, const std::vector<std::uint8_t>& payload) {
    starts.push_back(bytes.size());
    put(static_cast<std::uint16_t>(payload.size()));
    bytes.push_back(type);
    bytes.insert(bytes.end(), payload.begin(), payload.end());
  }
};

}  // namespace gust_test
