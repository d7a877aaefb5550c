# The 6-segment worm lengthened to 10 segments.
extends: worm-6.yaml
name: worm-10
segments: 10
