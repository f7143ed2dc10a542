# atlas_scale standing, hit from behind by the thesis's medicine ball (5-2-3): 13.6 kg on a
# 6.12 m rope released 2.54 m from its dead point (Eq. 5-12: 44.4 N s), default controller.
robot: atlas_scale
motion: standing
controller:
  type: default
duration_s: 4.0
push:
  kind: ball
  direction_deg: 0
  mass_kg: 13.6
  rope_m: 6.12
  release_offset_m: 2.54
