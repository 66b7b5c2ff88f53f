#!/usr/bin/env bash
# Builds and runs gust's libFuzzer targets (outside the CMake build and CI; docs/robustness.md,
# section "Fuzzing").
#   tests/fuzz/run.sh [target|all] [seconds]     (defaults: all, 600)
# Targets: ekf_front_end ukf_front_end mpc_controller qp guidance thrust_stand_csv ulog.
# Each target is built with Debian's clang (installed with apt-get when missing) with
# -fsanitize=fuzzer,address,undefined -O1 -g into build/fuzz/, and run for `seconds` with
# -max_total_time on the corpus build/fuzz/corpus/<target> (new inputs go there) seeded from
# tests/fuzz/seeds/<target>. Crashes land in build/fuzz/artifacts/<target>/; the log in
# build/fuzz-logs/<target>.log. Prints runs, runs/s and libFuzzer's final cov/ft line.
# Env: JOBS_NICE (default 10), FUZZ_FLAGS (extra libFuzzer flags), CXX (default clang++).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
target="${1:-all}"
seconds="${2:-600}"
all_targets="ekf_front_end ukf_front_end mpc_controller qp guidance thrust_stand_csv ulog"
cxx="${CXX:-clang++}"
nice_level="${JOBS_NICE:-10}"

ensure_clang() {
  local probe="$root/build/fuzz/.probe"
  mkdir -p "$root/build/fuzz"
  printf 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }\n' > "$probe.cpp"
  if ! command -v "$cxx" > /dev/null || ! "$cxx" -fsanitize=fuzzer,address,undefined "$probe.cpp" -o "$probe" 2> /dev/null; then
    echo "installing clang and libFuzzer (apt-get)" >&2
    local sudo=""
    [ "$(id -u)" -ne 0 ] && sudo="sudo"
    $sudo apt-get update -qq
    $sudo apt-get install -y -qq clang libclang-rt-dev
    cxx=clang++
  fi
  rm -f "$probe" "$probe.cpp"
}

build() {  # build <target>
  local t="$1" out="$root/build/fuzz/fuzz_$1"
  echo "== building $t" >&2
  nice -n "$nice_level" "$cxx" -std=c++17 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
    -O1 -g -I"$root/include" -I"$here" -isystem /usr/include/eigen3 \
    "$here/fuzz_$t.cpp" -o "$out"
}

run() {  # run <target>
  local t="$1" corpus="$root/build/fuzz/corpus/$1" art="$root/build/fuzz/artifacts/$1/"
  local log="$root/build/fuzz-logs/$1.log"
  mkdir -p "$corpus" "$art" "$root/build/fuzz-logs"
  local max_len=1024
  [ "$t" = thrust_stand_csv ] && max_len=8192
  [ "$t" = ulog ] && max_len=4096
  echo "== running $t for ${seconds} s (log: $log)" >&2
  local rc=0
  ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}" UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1" \
    nice -n "$nice_level" "$root/build/fuzz/fuzz_$t" -max_total_time="$seconds" -timeout=10 \
    -max_len="$max_len" -print_final_stats=1 -artifact_prefix="$art" ${FUZZ_FLAGS:-} \
    "$corpus" "$here/seeds/$t" > "$log" 2>&1 || rc=$?
  echo "-- $t: exit $rc"
  grep -E "DONE" "$log" | tail -1 || true
  grep -E "stat::number_of_executed_units|stat::average_exec_per_sec|stat::peak_rss_mb" "$log" || true
  grep -E "ERROR: |SUMMARY: |invariant violated|runtime error|Test unit written" "$log" | head -20 || true
  return "$rc"
}

ensure_clang
targets="$target"
[ "$target" = all ] && targets="$all_targets"
status=0
for t in $targets; do
  [ -f "$here/fuzz_$t.cpp" ] || { echo "unknown target $t (one of: $all_targets)" >&2; exit 2; }
  build "$t"
  run "$t" || status=1
done
exit "$status"
