# The 4-finger claw with 3 fingers.
extends: claw-4.yaml
name: claw-3
fingers: 3
