# A 8-legged centipede: the 6-legged design with 4 body segments.
extends: centipede-6.yaml
name: centipede-8
segments: 4
