// The ULog reader's core as flight-stack code is built (-fno-exceptions -fno-rtti): a log that
// parses, one cut short and one that is not a ULog come back as a status with the byte offset,
// never a throw (there is nothing to catch in this build).
#include <catch2/catch.hpp>

#include <cstdint>
#include <vector>

#include "gust/io/ulog_reader.hpp"

#if defined(__cpp_exceptions) || defined(__EXCEPTIONS)
#error "test_ulog_noexcept.cpp is the ULog reader's -fno-exceptions build"
#endif

TEST_CASE("noexcept: ulog reader reports errors as a status", "[noexcept][io]") {
  std::vector<std::uint8_t> b = {0x55, 0x4c, 0x6f, 0x67, 0x01, 0x12, 0x35, 0x01, 0, 0, 0, 0, 0, 0, 0, 0};
  const std::uint8_t fmt[] = "t:uint64_t timestamp;";
  b.push_back(sizeof fmt - 1);
  b.push_back(0);
  b.push_back('F');
  b.insert(b.end(), fmt, fmt + sizeof fmt - 1);
  const gust::io::UlogFile ok = gust::io::parse_ulog(b.data(), b.size());
  CHECK(ok.ok());
  CHECK(ok.formats.size() == 1);
  const gust::io::UlogFile cut = gust::io::parse_ulog(b.data(), b.size() - 3);
  CHECK(cut.error.status == gust::io::UlogStatus::kTruncated);
  CHECK(cut.error.offset == 16u);
  b[0] = 'X';
  CHECK(gust::io::parse_ulog(b.data(), b.size()).error.status == gust::io::UlogStatus::kNotUlog);
}
