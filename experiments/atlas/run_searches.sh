#!/bin/sh
# Regenerates experiments/atlas/{ball,z0_*}/ (issue 9 (a), (b)); one worker, ~15 min.
set -e
cd "$(dirname "$0")/../.."
for z0 in ${Z0S-1.05 1.07 1.10 1.12}; do
  vhip-wbc search experiments/atlas/scenarios/atlas_force_rear.yaml --directions 0 \
    --set initial.com_height_m=$z0 --min-impulse 0.15 --max-impulse 0.3 --resolution 0.005 \
    --rechecks 1 --workers 1 --no-boundary-logs --quiet --out experiments/atlas/z0_$z0
done
experiments/atlas/run_ball.sh
