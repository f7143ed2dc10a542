# g1 standing push (thesis 5-2-1 protocol): constant horizontal force at the chest push point
# for 0.15 s from t = 1 s; the search sets direction_deg, normalized_impulse, controller.type.
robot: g1
motion: standing
controller:
  type: default
duration_s: 4.0
push:
  direction_deg: 0
  normalized_impulse: 0.2
  duration_s: 0.15
  start_s: 1.0
