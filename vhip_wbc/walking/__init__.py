"""Walking (thesis chapter 6): footstep plan, ICP plan, swing trajectories, controller."""
