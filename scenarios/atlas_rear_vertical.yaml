# atlas_scale standing, rear push, vertical-motion controller with the thesis's Atlas values
# (5-2-3): z0 1.10 m (robot description), z_max 1.17 m, z̈_c 5.0 m/s². The thesis gives no
# Atlas jerk limit; Valkyrie's 80 m/s³ makes the 5 → −5 m/s² ramp take 0.125 s, which
# α = 0.4 does not cover, and the CoM overshoots z_max by 2-4 cm (experiments/atlas/README.md,
# overshoot analysis); 400 m/s³ keeps it within 1 cm.
robot: atlas_scale
motion: standing
controller:
  type: vertical_motion
  z_max_m: 1.17
  zdd_c: 5.0
  jerk_max: 400.0
duration_s: 4.0
push:
  direction_deg: 0
  normalized_impulse: 0.25
  duration_s: 0.15
  start_s: 1.0
