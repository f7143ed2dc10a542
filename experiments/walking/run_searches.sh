#!/usr/bin/env bash
# Walking max-push searches (issue 7 item 3; thesis Fig. 6-6 and 6-7), coarse: 8 directions,
# resolution 0.02 m/s, both controllers, push in right-foot single support 2 at fraction Δ.
# Usage: experiments/walking/run_searches.sh [WORKERS]   (resumable: re-run to continue)
set -euo pipefail
cd "$(dirname "$0")/../.."
W=${1:-2}
run() {  # run <out dir> <delta> <cmp outside (m)>
  local out=$1 d=$2 c=$3 t0
  t0=$(date +%s)
  vhip-wbc search scenarios/walking_push_search.yaml --directions 0:360:45 --resolution 0.02 \
    --max-impulse 0.4 --workers "$W" --no-boundary-logs --quiet --resume \
    --set push.support_fraction="$d" --set walking.cmp_outside_polygon_m="$c" --out "$out"
  echo "$out wall_s $(( $(date +%s) - t0 )) workers $W" | tee -a experiments/walking/search_wall_times.txt
}
run experiments/walking/polar_delta0.0 0.0 0.0
run experiments/walking/polar_delta0.0_cmp0.05 0.0 0.05
for d in 0.1 0.2 0.3 0.4 0.5; do run experiments/walking/polar_delta$d $d 0.0; done
run experiments/walking/polar_delta0.3_cmp0.05 0.3 0.05
