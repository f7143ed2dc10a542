# atlas_scale standing, rear push, default (constant-height) controller.
robot: atlas_scale
motion: standing
controller:
  type: default
duration_s: 4.0
push:
  direction_deg: 0
  normalized_impulse: 0.25
  duration_s: 0.15
  start_s: 1.0
