# valkyrie_scale standing, push from the rear (0°) at the chest for 0.15 s, controller
# `combined` (experiments/combined/README.md); the same trial as
# scenarios/valkyrie_rear_default.yaml but for the controller, so that searches can --set
# the combined controller's own keys (controller.angular_momentum=false, ...).
robot: valkyrie_scale
motion: standing
controller:
  type: combined
duration_s: 4.0
push:
  direction_deg: 0
  normalized_impulse: 0.25
  duration_s: 0.15
  start_s: 1.0
