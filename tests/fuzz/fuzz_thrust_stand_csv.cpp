// libFuzzer target: the thrust-stand CSV reader, gust::parse_thrust_stand_csv (offline code,
// built with exceptions). The bytes are the file. When the first byte is a control character
// (below 0x20, not tab/LF/CR) it is consumed and chooses the options (format, command unit,
// thrust and torque sign conventions); text seeds run with the defaults.
// Invariants: no crash, no sanitizer report, no exception other than ThrustStandCsvError (the
// reader's documented error for malformed input); on success every sample's command, voltage
// and thrust are finite, its time and torque finite or NaN ("not logged"), never infinite.
// Run: tests/fuzz/run.sh thrust_stand_csv.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <string_view>

#include "fuzz_input.hpp"
#include "gust/model/thrust_stand_csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  gust::ThrustStandCsvOptions o;
  if (size > 0 && data[0] < 0x20 && data[0] != '\t' && data[0] != '\n' && data[0] != '\r') {
    const unsigned b = data[0];
    o.format = static_cast<gust::CsvFormat>(b % 3);
    o.command_unit = static_cast<gust::CommandUnit>((b / 3) % 4);
    o.thrust_sign = static_cast<gust::SignConvention>((b / 12) % 3);
    o.torque_sign = static_cast<gust::SignConvention>((b / 4) % 3);
    ++data;
    --size;
  }
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  gust::ThrustStandLog log;
  try {
    log = gust::parse_thrust_stand_csv(text, o, "<fuzz>");
  } catch (const gust::ThrustStandCsvError&) {
    return 0;  // malformed input, reported as documented
  } catch (const std::exception& e) {
    std::fprintf(stderr, "unexpected exception: %s\n", e.what());
    GUST_FUZZ_CHECK(!"only ThrustStandCsvError may escape");
  }
  for (const gust::RotorSample& s : log.samples) {
    GUST_FUZZ_CHECK(std::isfinite(s.command));
    GUST_FUZZ_CHECK(std::isfinite(s.voltage));
    GUST_FUZZ_CHECK(std::isfinite(s.thrust_N));
    GUST_FUZZ_CHECK(!std::isinf(s.time_s));
    GUST_FUZZ_CHECK(!std::isinf(s.torque_Nm));
  }
  return 0;
}
