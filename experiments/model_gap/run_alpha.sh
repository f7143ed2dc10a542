#!/bin/sh
# Valkyrie, rear: alpha of the vertical-motion law (0.4 simulated, 0.8 on hardware, thesis
# 5-2-2; 0.6 between) with the valkyrie_sea preset over N draws (default 8, --seed 0: the
# first 4 draws are those of run_valkyrie_mc.sh), and the default controller over the same
# draws (paired). Resolution 0.01 m/s, bracket [0.25, 0.45].
set -e
cd "$(dirname "$0")/../.."
OUT=experiments/model_gap/runs/alpha
N=${N:-8}
S="python -m vhip_wbc search scenarios/valkyrie_rear_vertical.yaml --directions 0 --min-impulse 0.25 --max-impulse 0.45 \
  --resolution 0.01 --rechecks 0 --workers ${WORKERS:-1} --no-boundary-logs --quiet --samples $N --seed 0 \
  --set hardware.preset=valkyrie_sea ${RESUME:-}"
$S --controllers default --out $OUT/default_mc$N
for a in 0.4 0.8 0.6; do
  $S --controllers vertical_motion --set controller.alpha=$a --out $OUT/vm_alpha${a}_mc$N
done
