# A legless worm of 6 segments: moves by body undulation.
name: worm-6
kind: worm
segments: 6
