# atlas_scale standing, hit from behind by the thesis's medicine ball (5-2-3): 13.6 kg on a
# 6.12 m rope, released release_offset_m from its dead point (2.54 m: 44.4 N s, Eq. 5-12).
# Vertical motion with the thesis's Atlas values (z0 1.10, z_max 1.17, z̈_c 5.0); the search
# sets controller.type and bisects push.release_offset_m.
robot: atlas_scale
motion: standing
controller:
  type: vertical_motion
  z_max_m: 1.17
  zdd_c: 5.0
duration_s: 4.0
push:
  kind: ball
  direction_deg: 0
  mass_kg: 13.6
  rope_m: 6.12
  release_offset_m: 2.54
