#!/usr/bin/env bash
# Issue 14's tuning check (docs/replay.md, "Does the fit recover known noise?"): a simulator log
# with known noise — a hover under a random-walk external force of 0.3 m/s^2/sqrt(s) (x the mass),
# the state estimator's output with white noise of sigma 5 mm, 0.03 m/s, 0.005 rad, 0.01 rad/s —
# written as a PX4 ULog by gust_tests_sim's hidden case, fitted by gust_tune, and compared with
# the truth: each sigma within 20 %, the force random walk within a factor 1.5, and the replay
# with the fitted tuning no worse (RMS force error) than the best of gust_tune's hand-tuning grid.
#   examples/replay/check_tune.sh <gust_tests_sim> <dir with gust_tune> <work dir> [seconds]
# Not a CTest case: the search replays the log a few hundred times (use a release gust_tune).
set -euo pipefail
sim="$1" bin="$2" out="$3" seconds="${4:-60}"
mkdir -p "$out"
GUST_REPLAY_DIR="$out" GUST_REPLAY_SCENARIO=random_walk GUST_REPLAY_SECONDS="$seconds" \
  "$sim" "ulog replay: write the logs of the tool tests" > /dev/null
/usr/bin/time -f "gust_tune: %e s wall, %U s user" "$bin/gust_tune" "$out/sim.ulg" --truth "$out/sim_truth.csv" \
  --out "$out/tuning.yaml" | tee "$out/tune.txt"
awk -v pos=0.005 -v vel=0.03 -v att=0.005 -v rate=0.01 -v force=0.3 '
  function check(name, value, truth, tol, kind) {
    r = value / truth
    ok = (kind == "rel") ? (r >= 1 - tol && r <= 1 + tol) : (r >= 1 / tol && r <= tol)
    printf "%-21s fitted %.5g true %.5g ratio %.3f (%s %s): %s\n", name, value, truth, r,
           kind == "rel" ? "within" : "factor", kind == "rel" ? sprintf("%d %%", 100 * tol) : tol, ok ? "ok" : "FAIL"
    if (!ok) bad = 1
  }
  $1 == "meas_sigma_pos" { check($1, $2, pos, 0.2, "rel") }
  $1 == "meas_sigma_vel" { check($1, $2, vel, 0.2, "rel") }
  $1 == "meas_sigma_att" { check($1, $2, att, 0.2, "rel") }
  $1 == "meas_sigma_rate" { check($1, $2, rate, 0.2, "rel") }
  $1 == "force_accel_density" { check($1, $2, force, 1.5, "factor") }
  /^fitted RMS/ { print; if ($0 ~ /WORSE/) bad = 1 }
  END { exit bad }' "$out/tune.txt"
