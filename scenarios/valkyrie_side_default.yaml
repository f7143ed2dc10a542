# valkyrie_scale standing, push from the side (90°), default controller (thesis 5-2-1:
# constant force at the chest for 0.15 s). normalized_impulse = ∫F dt / m (Eq. 5-7).
robot: valkyrie_scale
motion: standing
controller:
  type: default
duration_s: 4.0
push:
  direction_deg: 90
  normalized_impulse: 0.25
  duration_s: 0.15
  start_s: 1.0
