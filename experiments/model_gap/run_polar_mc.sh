#!/bin/sh
# The 4-direction polar over N draws of the valkyrie_sea preset, both controllers, with the
# committed baseline's bracket (resolution 0.04 m/s): the Monte Carlo timing target (N=16).
set -e
cd "$(dirname "$0")/../.."
N=${N:-16}
vhip-wbc search scenarios/valkyrie_rear_default.yaml --set hardware.preset=valkyrie_sea \
  --directions 0,90,180,270 --resolution 0.04 --max-impulse 0.6 --rechecks 2 \
  --samples $N --seed 0 --workers ${WORKERS:-2} --no-boundary-logs --quiet \
  --out experiments/model_gap/runs/polar_valkyrie_sea_mc$N ${RESUME:-}
