# 10 s unpushed stand of valkyrie_scale under the default (constant-height) controller.
robot: valkyrie_scale
motion: standing
controller:
  type: default
duration_s: 10.0
