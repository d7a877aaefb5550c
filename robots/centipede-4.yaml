# A 4-legged centipede: the 6-legged design with 2 body segments.
extends: centipede-6.yaml
name: centipede-4
segments: 2
