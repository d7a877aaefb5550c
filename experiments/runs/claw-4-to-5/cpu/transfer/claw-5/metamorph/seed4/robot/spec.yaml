# Resolved spec of claw-5, written by morphogen; loads without its extends chain.
name: claw-5
description: ''
physics: {timestep: 0.005, friction: 1.0, jacobian: auto}
kind: claw
fingers: 5
arm:
  joints:
  - name: lift
    kind: slide
    axis: [0.0, 0.0, 1.0]
    range: [-0.25, 0.1]
    actuator: position
    gear: 20.0
    kp: 330.0
    damping: 5.0
    armature: 0.01
  kind: arm
  type: arm
  height: 0.45
  density: 500.0
palm: {kind: palm, radius: 0.06, thickness: 0.02, density: 800.0}
finger:
  links:
  - name: proximal
    length: 0.07
    radius: 0.012
    pitch: 30.0
    joints:
    - name: base
      kind: hinge
      axis: [0.0, 1.0, 0.0]
      range: [-30.0, 60.0]
      actuator: position
      gear: 20.0
      kp: 25.0
      damping: 0.1
      armature: 0.01
  - name: distal
    length: 0.06
    radius: 0.01
    pitch: 80.0
    joints:
    - name: tip
      kind: hinge
      axis: [0.0, 1.0, 0.0]
      range: [-10.0, 80.0]
      actuator: position
      gear: 20.0
      kp: 17.0
      damping: 0.1
      armature: 0.01
  density: 500.0
  kind: finger
  type: finger
