# atlas_scale standing, constant-force rear push (0.15 s at the chest, as 5-2-1), thesis
# Atlas vertical-motion values (5-2-3): z_max 1.17 m, z̈_c 5.0 m/s²; the search sets
# controller.type and push.normalized_impulse; initial.com_height_m sets z0 (issue 9 (b)).
robot: atlas_scale
motion: standing
controller:
  type: vertical_motion
  z_max_m: 1.17
  zdd_c: 5.0
duration_s: 4.0
push:
  direction_deg: 0
  normalized_impulse: 0.2
  duration_s: 0.15
  start_s: 1.0
