// Marker functions for instruction counting under QEMU (benchmarks/qemu/insn_between_markers.c):
// a benchmark brackets each measured call with gust_bench_begin(id) / gust_bench_end(id), and the
// plugin reports, per id, the guest instructions executed between them (calls, mean, min, max).
// Each marker does exactly one store, to gust_bench_slots[id]: the array is 256-aligned, so the
// low byte of the store address is the id. Id 0 is, by convention, an empty begin/end pair: its
// count is the constant marker overhead that every other interval includes.
//
// The markers are defined here (not only declared), so include this header in exactly one
// translation unit of a program. Outside QEMU they cost a call and a store each.
#pragma once

extern "C" {
alignas(256) volatile unsigned char gust_bench_slots[256];

// noipa: no inlining, cloning or constant propagation into a specialised copy, so that every
// call reaches the one symbol the plugin instruments.
__attribute__((noipa, used)) void gust_bench_begin(unsigned id) { gust_bench_slots[id & 0xffu] = 1; }
__attribute__((noipa, used)) void gust_bench_end(unsigned id) { gust_bench_slots[id & 0xffu] = 2; }
}

namespace gust_bench {
/// The marker overhead pair (id 0); call it a few times before the measured runs.
inline void measure_marker_overhead(int times = 8) {
  for (int i = 0; i < times; ++i) {
    gust_bench_begin(0);
    gust_bench_end(0);
  }
}
}  // namespace gust_bench
