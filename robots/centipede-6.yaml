# The paper's training centipede: 3 body segments, 6 legs.
name: centipede-6
kind: centipede
segments: 3
