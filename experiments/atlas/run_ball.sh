#!/bin/sh
# Issue 9 (a): maximum recoverable release offset of the thesis's ball, both controllers.
set -e
cd "$(dirname "$0")/../.."
for zdd in 5.0 2.4; do
  vhip-wbc search experiments/atlas/scenarios/atlas_ball.yaml --directions 0 \
    --set controller.zdd_c=$zdd --min-impulse 1.0 --max-impulse 3.0 --impulse-cap 6.0 \
    --resolution 0.05 --rechecks 1 --workers 1 --no-boundary-logs --quiet \
    --out experiments/atlas/ball_zddc$zdd
done
