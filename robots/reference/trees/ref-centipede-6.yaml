# The MeMo paper's centipede-6 in its layout (L5 N L5 N L5); robots/reference/make_reference_robots.py
name: ref-centipede-6
kind: tree
description: The MeMo paper's centipede-6 in its layout (L5 N L5 N L5); robots/reference/make_reference_robots.py
root:
  name: seg0
  use: segment
  length: 0.12
  radius: 0.045
  gap: 0.02
modules:
- name: seg1
  use: segment
  attach: seg0.back
  length: 0.12
  radius: 0.045
  gap: 0.02
  joints:
  - name: yaw
    axis:
    - 0
    - 0
    - 1
    range:
    - -30
    - 30
    gear: 15
- name: seg2
  use: segment
  attach: seg1.back
  length: 0.12
  radius: 0.045
  gap: 0.02
  joints:
  - name: yaw
    axis:
    - 0
    - 0
    - 1
    range:
    - -30
    - 30
    gear: 15
- name: seg3
  use: segment
  attach: seg2.back
  length: 0.12
  radius: 0.045
  gap: 0.02
  joints:
  - name: yaw
    axis:
    - 0
    - 0
    - 1
    range:
    - -30
    - 30
    gear: 15
- name: seg4
  use: segment
  attach: seg3.back
  length: 0.12
  radius: 0.045
  gap: 0.02
  joints:
  - name: yaw
    axis:
    - 0
    - 0
    - 1
    range:
    - -30
    - 30
    gear: 15
- name: seg0/left_leg
  use: leg
  type: leg5
  attach: seg0.left
  mirror: true
  links:
  - name: link0
    length: 0.15
    radius: 0.025
    pitch: 0
    joints:
    - name: swing
      axis:
      - 0
      - 0
      - 1
      range:
      - -40
      - 40
      gear: 12
  - name: link1
    length: 0.1
    radius: 0.025
    pitch: 20
    joints:
    - name: roll0
      axis:
      - 1
      - 0
      - 0
      range:
      - -40
      - 40
      gear: 12
  - name: link2
    length: 0.1
    radius: 0.025
    pitch: 40
    joints:
    - name: roll1
      axis:
      - 1
      - 0
      - 0
      range:
      - -40
      - 40
      gear: 10
  - name: link3
    length: 0.1
    radius: 0.025
    pitch: 60
    joints:
    - name: swing1
      axis:
      - 0
      - 0
      - 1
      range:
      - -40
      - 40
      gear: 8
  - name: link4
    length: 0.1
    radius: 0.025
    pitch: 60
    joints:
    - name: lift
      axis:
      - 1
      - 0
      - 0
      range:
      - -40
      - 40
      gear: 8
- name: seg2/left_leg
  use: leg
  type: leg5
  attach: seg2.left
  mirror: true
  links:
  - name: link0
    length: 0.15
    radius: 0.025
    pitch: 0
    joints:
    - name: swing
      axis:
      - 0
      - 0
      - 1
      range:
      - -40
      - 40
      gear: 12
  - name: link1
    length: 0.1
    radius: 0.025
    pitch: 20
    joints:
    - name: roll0
      axis:
      - 1
      - 0
      - 0
      range:
      - -40
      - 40
      gear: 12
  - name: link2
    length: 0.1
    radius: 0.025
    pitch: 40
    joints:
    - name: roll1
      axis:
      - 1
      - 0
      - 0
      range:
      - -40
      - 40
      gear: 10
  - name: link3
    length: 0.1
    radius: 0.025
    pitch: 60
    joints:
    - name: swing1
      axis:
      - 0
      - 0
      - 1
      range:
      - -40
      - 40
      gear: 8
  - name: link4
    length: 0.1
    radius: 0.025
    pitch: 60
    joints:
    - name: lift
      axis:
      - 1
      - 0
      - 0
      range:
      - -40
      - 40
      gear: 8
- name: seg4/left_leg
  use: leg
  type: leg5
  attach: seg4.left
  mirror: true
  links:
  - name: link0
    length: 0.15
    radius: 0.025
    pitch: 0
    joints:
    - name: swing
      axis:
      - 0
      - 0
      - 1
      range:
      - -40
      - 40
      gear: 12
  - name: link1
    length: 0.1
    radius: 0.025
    pitch: 20
    joints:
    - name: roll0
      axis:
      - 1
      - 0
      - 0
      range:
      - -40
      - 40
      gear: 12
  - name: link2
    length: 0.1
    radius: 0.025
    pitch: 40
    joints:
    - name: roll1
      axis:
      - 1
      - 0
      - 0
      range:
      - -40
      - 40
      gear: 10
  - name: link3
    length: 0.1
    radius: 0.025
    pitch: 60
    joints:
    - name: swing1
      axis:
      - 0
      - 0
      - 1
      range:
      - -40
      - 40
      gear: 8
  - name: link4
    length: 0.1
    radius: 0.025
    pitch: 60
    joints:
    - name: lift
      axis:
      - 1
      - 0
      - 0
      range:
      - -40
      - 40
      gear: 8
