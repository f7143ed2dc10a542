#!/bin/sh
# Valkyrie, rear: the valkyrie_sea preset over N draws (both controllers), and the
# vertical-motion controller with the hardware's alpha 0.8 (thesis 5-2-2) over the same draws.
set -e
cd "$(dirname "$0")/../.."
OUT=experiments/model_gap/runs
N=${N:-4}
S="vhip-wbc search scenarios/valkyrie_rear_vertical.yaml --directions 0 --min-impulse 0.25 --max-impulse 0.45 \
  --resolution 0.01 --rechecks 0 --workers ${WORKERS:-2} --no-boundary-logs --quiet --samples $N --seed 0"
$S --set hardware.preset=valkyrie_sea --out $OUT/valkyrie_sea_mc$N
$S --set hardware.preset=valkyrie_sea --set controller.alpha=0.8 --controllers vertical_motion --out $OUT/valkyrie_sea_alpha0.8_mc$N
