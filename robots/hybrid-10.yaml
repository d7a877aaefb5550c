# The hybrid lengthened to 10 body segments (5 worm + 5 legged, 10 legs).
extends: hybrid-6.yaml
name: hybrid-10
worm_segments: 5
legged_segments: 5
