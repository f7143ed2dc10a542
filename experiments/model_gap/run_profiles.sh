#!/bin/sh
# Push profile at equal impulse (Valkyrie, rear, perfect robot): constant, half-sine,
# triangle and a hand-like measured shape, both controllers.
set -e
cd "$(dirname "$0")/../.."
OUT=experiments/model_gap/runs
for prof in constant half_sine triangle samples; do
  extra=""
  [ "$prof" = samples ] && extra="--set push.profile_csv=experiments/model_gap/push_hand_like.csv --set push.duration_s=null"
  vhip-wbc search scenarios/valkyrie_rear_vertical.yaml --directions 0 --set push.profile=$prof $extra \
    --min-impulse 0.25 --max-impulse 0.45 --resolution 0.005 --rechecks 0 --workers ${WORKERS:-2} \
    --no-boundary-logs --quiet --out $OUT/profile_$prof
done
