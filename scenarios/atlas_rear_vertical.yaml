# atlas_scale standing, rear push, vertical-motion controller with the thesis's Atlas values
# (5-2-3): z0 1.10 m (robot description), z_max 1.17 m, z̈_c 5.0 m/s².
robot: atlas_scale
motion: standing
controller:
  type: vertical_motion
  z_max_m: 1.17
  zdd_c: 5.0
duration_s: 4.0
push:
  direction_deg: 0
  normalized_impulse: 0.25
  duration_s: 0.15
  start_s: 1.0
