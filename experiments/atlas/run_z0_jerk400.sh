#!/bin/sh
# Issue 9 (b) variant: the z0 sweep of the vertical-motion controller with jerk_max 400
# (the 80 m/s³ of Valkyrie's 5-2-1 overshoots z_max on atlas_scale: see README, overshoot.json).
set -e
cd "$(dirname "$0")/../.."
for z0 in 1.05 1.07 1.10 1.12; do
  vhip-wbc search experiments/atlas/scenarios/atlas_force_rear.yaml --directions 0 \
    --controllers vertical_motion --set initial.com_height_m=$z0 --set controller.jerk_max=400 \
    --min-impulse 0.15 --max-impulse 0.3 --resolution 0.005 \
    --rechecks 1 --workers 1 --no-boundary-logs --quiet --out experiments/atlas/z0_${z0}_jerk400
done
