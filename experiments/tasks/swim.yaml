# Swimming along +x for the imported dm_control swimmers (experiments/swimmer-6-to-12.yaml).
# dm_control's swimmer control step (0.03 s: 15 physics steps of 0.002 s) and an 8 s episode.
# The reward is the forward velocity alone, less a small action penalty: the swimmer's motors
# are weak (gear 5e-4) and it swims a few cm/s, so the walkers' orientation bonus (~50 per
# episode, upright being constant in the plane) and their 0.7 action weight drowned it (a first
# expert under locomotion-frozen learned to keep still: docs/RESULTS.md).
extends: locomotion-flat
frame_skip: 15
episode_steps: 256
action_weight: 0.01
orientation_weight: 0.0
