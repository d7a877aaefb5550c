# Worm segments in front, legged segments behind: 3 + 3 body segments, 6 legs.
name: hybrid-6
kind: hybrid
worm_segments: 3
legged_segments: 3
