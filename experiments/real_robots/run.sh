#!/usr/bin/env bash
# Regenerate experiments/real_robots/: 10 s unpushed stands and the standing max-push searches
# of both controllers on talos and g1 (one trial at a time; about 5 minutes on one core).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=experiments/real_robots
for robot in talos g1; do
  for controller in default vertical_motion; do
    vhip-wbc trial scenarios/valkyrie_stand.yaml --set robot=$robot --set duration_s=10 \
      --set controller.type=$controller --no-log --json > $out/stand/${robot}_${controller}.json
  done
  vhip-wbc search $out/scenarios/${robot}_push.yaml --directions 0,90,180,270 --resolution 0.01 \
    --out $out/$robot --workers 1 --no-boundary-logs --quiet
done
python $out/summary.py
