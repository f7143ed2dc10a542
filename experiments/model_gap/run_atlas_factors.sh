#!/bin/sh
# Atlas (z0 1.10 m, z_max 1.17 m, z̈_c 5.0, jerk 400; force push from behind, 0.15 s):
# the perfect robot, the atlas_hydraulic preset, and each of its factors alone at the
# preset's magnitude (one draw, hardware.seed 0; common random numbers).
set -e
cd "$(dirname "$0")/../.."
OUT=experiments/model_gap/runs
S="vhip-wbc search scenarios/atlas_rear_vertical.yaml --directions 0 --min-impulse 0.2 --max-impulse 0.45 \
  --resolution 0.01 --rechecks 0 --workers ${WORKERS:-2} --no-boundary-logs --quiet"
$S --out $OUT/atlas_perfect
$S --set hardware.preset=atlas_hydraulic --out $OUT/atlas_preset
$S --set hardware.sensing.latency_ticks=3 --out $OUT/atlas_latency
$S --set "hardware.sensing={base_velocity_noise_mps: 0.03, base_angular_velocity_noise_radps: 0.03, joint_velocity_noise_radps: 0.1}" --out $OUT/atlas_velocity_noise
$S --set "hardware.actuation={coulomb_nm: 2.0, stiction_nm: 8.0, viscous_nms: 1.0}" --out $OUT/atlas_stiction
$S --set "hardware.actuation={delay_ticks: 2, bandwidth_hz: 15.0, torque_noise_nm: 3.0}" --out $OUT/atlas_torque_tracking
$S --set "hardware.model={mass_scale: 1.03}" --set "hardware.sensing={com_bias_m: [0.01, 0.0]}" --out $OUT/atlas_model_error
