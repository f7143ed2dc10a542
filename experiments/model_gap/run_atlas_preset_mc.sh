#!/bin/sh
# Atlas-like, atlas_hydraulic preset over N draws (default 4, --seed 0; both controllers see
# the same draws): is the one-draw answer of run_atlas_sensitivity.sh / run_atlas_ball.sh
# (hardware.seed 0) typical? Force push: resolution 0.005 m/s; ball: 0.05 m of release offset.
set -e
cd "$(dirname "$0")/../.."
OUT=experiments/model_gap/runs
N=${N:-4}
python -m vhip_wbc search scenarios/atlas_rear_vertical.yaml --directions 0 --min-impulse 0.2 --max-impulse 0.45 \
  --resolution 0.005 --rechecks 0 --workers "${WORKERS:-1}" --no-boundary-logs --quiet \
  --set hardware.preset=atlas_hydraulic --samples "$N" --seed 0 ${RESUME:-} --out $OUT/atlas_sens/preset_mc$N
[ -n "$FORCE_ONLY" ] && exit 0
python -m vhip_wbc search experiments/atlas/scenarios/atlas_ball.yaml --directions 0 --set controller.jerk_max=400 \
  --min-impulse 1.5 --max-impulse 3.5 --impulse-cap 6.0 --resolution 0.05 --rechecks 0 --workers "${WORKERS:-1}" \
  --no-boundary-logs --quiet --set hardware.preset=atlas_hydraulic --samples "$N" --seed 0 ${RESUME:-} \
  --out $OUT/atlas_ball/preset_mc$N
# the one factor that matters most alone (2a), over the same N draws (force push)
[ -n "$SKIP_FACTOR" ] && exit 0
python -m vhip_wbc search scenarios/atlas_rear_vertical.yaml --directions 0 --min-impulse 0.2 --max-impulse 0.45 \
  --resolution 0.005 --rechecks 0 --workers "${WORKERS:-1}" --no-boundary-logs --quiet \
  --set "hardware.sensing={base_velocity_noise_mps: 0.03, base_angular_velocity_noise_radps: 0.03, joint_velocity_noise_radps: 0.1}" \
  --samples "$N" --seed 0 ${RESUME:-} --out $OUT/atlas_sens/velocity_noise_x1_mc$N
