#!/bin/bash
# Speed §11: the README's quick start with boundary logs, main vs this branch, interleaved,
# plus the same search without logs (the floor). Prints each run's last line
# ("N trials run, ... T s") and the medians. Warm numba caches first (one run of each).
#   MAIN=/work/main BRANCH=/work/wt-s7log ROUNDS=3 experiments/speed/bench_boundary_logs.sh
MAIN=${MAIN:-/work/main}
BRANCH=${BRANCH:-$(cd "$(dirname "$0")/../.." && pwd)}
ROUNDS=${ROUNDS:-3}
TMP=${TMP_OUT:-/tmp/bench_boundary_logs}
ARGS="scenarios/valkyrie_rear_default.yaml --directions 0,90,180,270 --resolution 0.02 --quiet"
run() { # tree out [extra]
  rm -rf "$2"; (cd "$1" && PYTHONPATH="$1" python3 -m vhip_wbc search $ARGS --out "$2" $3 2>&1 | tail -1)
}
declare -A T
for r in $(seq 1 "$ROUNDS"); do
  for arm in main branch nolog; do
    case $arm in
      main) line=$(run "$MAIN" "$TMP/main_$r") ;;
      branch) line=$(run "$BRANCH" "$TMP/branch_$r") ;;
      nolog) line=$(run "$BRANCH" "$TMP/nolog_$r" --no-boundary-logs) ;;
    esac
    echo "$arm round $r: $line"
    T[$arm]="${T[$arm]} $(echo "$line" | sed -E 's/.* ([0-9.]+) s;.*/\1/')"
  done
done
for arm in main branch nolog; do
  echo "$arm median: $(echo ${T[$arm]} | tr ' ' '\n' | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}') s (${T[$arm]} )"
done
