# Atlas walking (thesis 6-3-2): atlas_scale, 0.4 m steps with Table 6-1's timing
# (single support 0.6 s, double support 0.25 s), vertical-motion controller; a push from
# behind is added with --set push.direction_deg=0 --set push.normalized_impulse=I
# --set push.duration_s=0.03 --set push.step=2 --set push.support_fraction=0.0.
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
