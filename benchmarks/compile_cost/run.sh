#!/usr/bin/env bash
# Compile cost of fixed user translation units (benchmarks/compile_cost/*.cpp): user CPU seconds
# and peak memory of one compiler run each, the best of --repeat runs (a shared machine only
# ever makes a compile slower). A benchmark, not a test: nothing here asserts a figure.
#
#   benchmarks/compile_cost/run.sh [--repeat N] [--flags "-O2"] [--cxx g++] [FILE.cpp ...]
#
# Needs GNU time (Debian: apt-get install time) and Eigen 3.4 (libeigen3-dev).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
repeat=1
flags="-O2"
cxx=${CXX:-g++}
files=()
while [ $# -gt 0 ]; do
  case "$1" in
    --repeat) repeat=$2; shift 2 ;;
    --flags) flags=$2; shift 2 ;;
    --cxx) cxx=$2; shift 2 ;;
    -h|--help) sed -n '2,8p' "$0"; exit 0 ;;
    *) files+=("$1"); shift ;;
  esac
done
[ ${#files[@]} -gt 0 ] || files=("$here"/*.cpp)
[ -x /usr/bin/time ] || { echo "run.sh: /usr/bin/time not found (apt-get install time)" >&2; exit 1; }
eigen=$(pkg-config --cflags eigen3 2>/dev/null || echo "-I/usr/include/eigen3")
echo "compiler: $($cxx --version | head -1)"
echo "flags: -std=c++17 $flags   (best of $repeat)"
printf '%-28s %10s %12s\n' "file" "CPU [s]" "peak [MB]"
status=0
for f in "${files[@]}"; do
  best_t="" best_m=""
  for _ in $(seq "$repeat"); do
    out=$(mktemp)
    if ! /usr/bin/time -o "$out" -f "%U %M" "$cxx" -std=c++17 $flags -I"$root/include" $eigen -c "$f" -o /dev/null; then
      echo "run.sh: $f does not compile" >&2
      status=1
      rm -f "$out"
      continue 2
    fi
    read -r t m < "$out"
    rm -f "$out"
    if [ -z "$best_t" ] || awk "BEGIN{exit !($t < $best_t)}"; then best_t=$t; fi
    if [ -z "$best_m" ] || [ "$m" -lt "$best_m" ]; then best_m=$m; fi
  done
  printf '%-28s %10.2f %12.0f\n' "$(basename "$f")" "$best_t" "$(awk "BEGIN{print $best_m/1024}")"
done
exit $status
