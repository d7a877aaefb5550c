# A 12-legged centipede: the 6-legged design with 6 body segments.
extends: centipede-6.yaml
name: centipede-12
segments: 6
