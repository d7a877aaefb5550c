# The 4-finger claw with 5 fingers.
extends: claw-4.yaml
name: claw-5
fingers: 5
