#!/bin/sh
# Atlas-like with the thesis's ball push (5-2-3: 13.6 kg on a 6.12 m rope; the search bisects
# push.release_offset_m, resolution 0.05 m), z0 1.10 m, z_max 1.17 m, z̈_c 5.0, jerk 400:
# the perfect robot, the atlas_hydraulic preset, and the preset without / with only the
# factors that matter most in the force-push sweep (run_atlas_sensitivity.sh). One draw,
# hardware.seed 0 for both controllers (paired). Ball trials share no prefix (the ball
# swings from t = 0): ~7 trials per controller, ~10 s each on a loaded machine.
set -e
cd "$(dirname "$0")/../.."
OUT=experiments/model_gap/runs/atlas_ball
run() {
  name=$1; shift
  [ -f "$OUT/$name/results.json" ] && return 0
  rm -rf "$OUT/$name"
  python -m vhip_wbc search experiments/atlas/scenarios/atlas_ball.yaml --directions 0 --set controller.jerk_max=400 \
    --min-impulse 1.5 --max-impulse 3.5 --impulse-cap 6.0 --resolution 0.05 --rechecks 0 --workers "${WORKERS:-1}" \
    --no-boundary-logs --quiet --set hardware.seed=0 "$@" --out "$OUT/$name"
}
P="--set hardware.preset=atlas_hydraulic"
run perfect
run preset $P
run preset_no_velocity_noise $P --set hardware.sensing.base_velocity_noise_mps=0 \
  --set hardware.sensing.base_angular_velocity_noise_radps=0 --set hardware.sensing.joint_velocity_noise_radps=0
run preset_no_latency $P --set hardware.sensing.latency_ticks=0
run velocity_noise_x1 --set "hardware.sensing={base_velocity_noise_mps: 0.03, base_angular_velocity_noise_radps: 0.03, joint_velocity_noise_radps: 0.1}"
run latency_3 --set hardware.sensing.latency_ticks=3
# the factor that matters most, over its magnitudes (x0.5, x2; x1 above), and latency 6 ticks
run velocity_noise_x0.5 --set "hardware.sensing={base_velocity_noise_mps: 0.015, base_angular_velocity_noise_radps: 0.015, joint_velocity_noise_radps: 0.05}"
run velocity_noise_x2 --set "hardware.sensing={base_velocity_noise_mps: 0.06, base_angular_velocity_noise_radps: 0.06, joint_velocity_noise_radps: 0.2}"
run latency_6 --set hardware.sensing.latency_ticks=6
