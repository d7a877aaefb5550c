# Resolved spec of worm-10, written by morphogen; loads without its extends chain.
name: worm-10
description: ''
physics: {timestep: 0.005, friction: 1.0, jacobian: auto}
kind: worm
segments: 10
segment:
  joints:
  - name: yaw
    kind: hinge
    axis: [0.0, 0.0, 1.0]
    range: [-30.0, 30.0]
    actuator: motor
    gear: 15.0
    kp: 20.0
    damping: 0.5
    armature: 0.01
  - name: pitch
    kind: hinge
    axis: [0.0, 1.0, 0.0]
    range: [-20.0, 20.0]
    actuator: motor
    gear: 15.0
    kp: 20.0
    damping: 0.5
    armature: 0.01
  kind: segment
  type: segment
  shape: capsule
  length: 0.2
  radius: 0.05
  gap: 0.04
  density: 600.0
head: {kind: head, radius: 0.06, density: 400.0}
