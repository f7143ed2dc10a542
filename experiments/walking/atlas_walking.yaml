# Atlas walking (thesis 6-3-2): atlas_scale, 0.4 m steps with Table 6-1's timing
# (single support 0.6 s, double support 0.25 s), vertical-motion controller, a push from
# behind at the start of single support 2 (the positive-alignment action fires).
robot: atlas_scale
motion: walking
controller:
  type: vertical_motion
walking:
  steps: 10
  step_length_m: 0.4
  step_width_m: 0.275
  single_support_s: 0.6
  double_support_s: 0.25
  # the CMP toe knot these Atlas results were made with (valkyrie_scale's default moved
  # to 0.09 m, calibrated on Valkyrie's Δ = 0 default pair, issue 17 fourth session)
  cmp_toe_m: 0.04
push:                    # the shown push (unpushed 10-step walk: this section removed)
  direction_deg: 0
  normalized_impulse: 0.2
  duration_s: 0.03
  step: 2
  support_fraction: 0.0
