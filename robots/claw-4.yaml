# The paper's training claw: an arm that lifts a palm with 4 two-phalanx fingers.
name: claw-4
kind: claw
fingers: 4
