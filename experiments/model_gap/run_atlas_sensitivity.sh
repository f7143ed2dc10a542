#!/bin/sh
# Atlas-like (z0 1.10 m, z_max 1.17 m, z̈_c 5.0, jerk 400), rear FORCE push (0.15 s): the gain
# of vertical motion vs each single factor of the atlas_hydraulic preset at several
# MAGNITUDES, and the preset with one factor removed (leave-one-out). One draw per point,
# hardware.seed 0 for both controllers (paired, common random numbers: every factor's noise
# sequence is the same whatever else is on). Resolution 0.005 m/s (final bracket 0.0039).
# A finished point (results.json present) is skipped: re-running continues.
set -e
cd "$(dirname "$0")/../.."
OUT=experiments/model_gap/runs/atlas_sens
WORKERS=${WORKERS:-1}
run() {
  name=$1; shift
  [ -f "$OUT/$name/results.json" ] && return 0
  rm -rf "$OUT/$name"
  # shellcheck disable=SC2086
  python -m vhip_wbc search scenarios/atlas_rear_vertical.yaml --directions 0 --min-impulse 0.2 --max-impulse 0.45 \
    --resolution 0.005 --rechecks 0 --workers "$WORKERS" --no-boundary-logs --quiet \
    --set hardware.seed=0 "$@" --out "$OUT/$name"
}
P="--set hardware.preset=atlas_hydraulic"
run perfect
run preset $P
# leave one out of the preset
run preset_no_latency $P --set hardware.sensing.latency_ticks=0
run preset_no_velocity_noise $P --set hardware.sensing.base_velocity_noise_mps=0 \
  --set hardware.sensing.base_angular_velocity_noise_radps=0 --set hardware.sensing.joint_velocity_noise_radps=0
run preset_no_position_noise $P --set hardware.sensing.base_position_noise_m=0 \
  --set hardware.sensing.base_orientation_noise_rad=0 --set hardware.sensing.joint_position_noise_rad=0
run preset_no_friction $P --set hardware.actuation.coulomb_nm=0 --set hardware.actuation.stiction_nm=0 \
  --set hardware.actuation.viscous_nms=0
run preset_no_torque_tracking $P --set hardware.actuation.delay_ticks=0 --set hardware.actuation.bandwidth_hz=null \
  --set hardware.actuation.torque_noise_nm=0
run preset_no_model_error $P --set hardware.model.mass_scale_sigma=0 --set hardware.sensing.com_bias_sigma_m=0
# single factors, magnitudes (x1 = the preset's value)
for n in 1 3 6; do run latency_$n --set hardware.sensing.latency_ticks=$n; done
for k in 0.5:0.015:0.05 1:0.03:0.1 1.5:0.045:0.15 2:0.06:0.2; do
  x=${k%%:*}; r=${k#*:}; b=${r%%:*}; j=${r#*:}
  run velocity_noise_x$x --set "hardware.sensing={base_velocity_noise_mps: $b, base_angular_velocity_noise_radps: $b, joint_velocity_noise_radps: $j}"
done
run velocity_noise_base_x1 --set "hardware.sensing={base_velocity_noise_mps: 0.03, base_angular_velocity_noise_radps: 0.03}"
run velocity_noise_joint_x1 --set "hardware.sensing={joint_velocity_noise_radps: 0.1}"
for k in 1:0.003:0.005:0.002 2:0.006:0.01:0.004; do
  x=${k%%:*}; r=${k#*:}; p=${r%%:*}; r=${r#*:}; o=${r%%:*}; j=${r#*:}
  run position_noise_x$x --set "hardware.sensing={base_position_noise_m: $p, base_orientation_noise_rad: $o, joint_position_noise_rad: $j}"
done
for k in 1:2:8:1 2:4:16:2 4:8:32:4; do
  x=${k%%:*}; r=${k#*:}; c=${r%%:*}; r=${r#*:}; s=${r%%:*}; v=${r#*:}
  run friction_x$x --set "hardware.actuation={coulomb_nm: $c, stiction_nm: $s, viscous_nms: $v}"
done
for f in 30 15 7.5; do run bandwidth_${f}hz --set hardware.actuation.bandwidth_hz=$f; done
for n in 2 4; do run torque_delay_$n --set hardware.actuation.delay_ticks=$n; done
for s in 3 6; do run torque_noise_$s --set hardware.actuation.torque_noise_nm=$s; done
for k in 0.5:0.015:0.005 1:0.03:0.01 2:0.06:0.02; do
  x=${k%%:*}; r=${k#*:}; m=${r%%:*}; c=${r#*:}
  run model_error_x$x --set hardware.model.mass_scale_sigma=$m --set hardware.sensing.com_bias_sigma_m=$c
done
