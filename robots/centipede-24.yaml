# A 24-legged centipede: the 6-legged design with 12 body segments.
extends: centipede-6.yaml
name: centipede-24
segments: 12
