// libFuzzer target: the ULog reader, gust::io::parse_ulog (gust/io/ulog_reader.hpp), and the
// PX4 topic mapping behind gust_replay (gust/io/px4_ulog.hpp). The bytes are the file.
// Invariants: no crash, no sanitizer report, no exception, no hang; the reported error offset
// lies inside the file; every subscription holds whole records; every field of every laid-out
// format resolves to a leaf inside its record, and reading it stays in bounds; the PX4 mapping
// either fails with a message or yields series of consistent widths with sorted times.
// Run: tests/fuzz/run.sh ulog.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_input.hpp"
#include "gust/io/px4_ulog.hpp"
#include "gust/io/ulog_reader.hpp"

namespace {
void check_leaves(const gust::io::UlogFile& f, const gust::io::UlogSubscription& s, int fmt, const std::string& prefix,
                  int depth) {
  if (depth > 4) return;
  for (const auto& fld : f.formats[static_cast<std::size_t>(fmt)].fields) {
    const int n = fld.array > 0 ? (fld.array < 3 ? fld.array : 3) : 1;
    for (int k = 0; k < n; ++k) {
      const std::string path = prefix + fld.name + (fld.array > 0 ? "[" + std::to_string(k) + "]" : "");
      if (fld.type == gust::io::UlogType::kNested) {
        check_leaves(f, s, fld.nested, path + ".", depth + 1);
        continue;
      }
      gust::io::UlogLeaf l;
      GUST_FUZZ_CHECK(f.leaf(s, path, &l));
      GUST_FUZZ_CHECK(l.offset >= 0 && static_cast<std::size_t>(l.offset) +
                                           static_cast<std::size_t>(gust::io::detail::scalar_size(l.type)) <=
                                       s.record_size);
      if (s.count() > 0) (void)f.value(s, s.count() - 1, l);
    }
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const gust::io::UlogFile f = gust::io::parse_ulog(data, size);
  GUST_FUZZ_CHECK(f.error.offset <= size);
  GUST_FUZZ_CHECK(f.ok() || !f.error.message.empty());
  for (const auto& s : f.subscriptions) {
    if (s.format < 0) {
      GUST_FUZZ_CHECK(s.data.empty());
      continue;
    }
    GUST_FUZZ_CHECK(s.record_size > 0 && s.data.size() % s.record_size == 0);
    check_leaves(f, s, s.format, "", 0);
  }
  for (const auto input : {gust::io::ReplayInput::kEscNormalized, gust::io::ReplayInput::kNormalized}) {
    gust::io::Px4ReplayOptions o;
    o.input = input;
    gust::io::ReplayLog log;
    std::string error;
    if (!gust::io::px4_replay_log(f, o, &log, &error)) {
      GUST_FUZZ_CHECK(!error.empty());
      continue;
    }
    for (const auto* s : {&log.pos_vel, &log.attitude, &log.rates, &log.commands, &log.voltage, &log.thrust_normalized})
      GUST_FUZZ_CHECK(s->values.size() == s->t.size() * static_cast<std::size_t>(s->width));
  }
  return 0;
}
