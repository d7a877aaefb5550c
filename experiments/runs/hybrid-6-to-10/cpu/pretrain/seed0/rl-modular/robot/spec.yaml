# Resolved spec of hybrid-6, written by morphogen; loads without its extends chain.
name: hybrid-6
description: ''
physics: {timestep: 0.005, friction: 1.0, jacobian: auto}
kind: hybrid
worm_segments: 3
legged_segments: 3
worm_segment:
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
leg:
  links:
  - name: thigh
    length: 0.16
    radius: 0.03
    pitch: 15.0
    joints:
    - name: hip_yaw
      kind: hinge
      axis: [0.0, 0.0, 1.0]
      range: [-35.0, 35.0]
      actuator: motor
      gear: 12.0
      kp: 20.0
      damping: 0.5
      armature: 0.01
    - name: hip_pitch
      kind: hinge
      axis: [1.0, 0.0, 0.0]
      range: [-30.0, 40.0]
      actuator: motor
      gear: 12.0
      kp: 20.0
      damping: 0.5
      armature: 0.01
  - name: shin
    length: 0.2
    radius: 0.025
    pitch: 70.0
    joints:
    - name: knee
      kind: hinge
      axis: [1.0, 0.0, 0.0]
      range: [-40.0, 40.0]
      actuator: motor
      gear: 10.0
      kp: 20.0
      damping: 0.5
      armature: 0.01
  density: 1000.0
  kind: leg
  type: leg
head: {kind: head, radius: 0.06, density: 400.0}
