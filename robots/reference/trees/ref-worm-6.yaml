# The MeMo paper's worm-6 in its layout (N N L1 N N L2 N N L2); robots/reference/make_reference_robots.py
name: ref-worm-6
kind: tree
description: The MeMo paper's worm-6 in its layout (N N L1 N N L2 N N L2); robots/reference/make_reference_robots.py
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
- name: seg5
  use: segment
  attach: seg4.back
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
- name: seg6
  use: segment
  attach: seg5.back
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
- name: seg7
  use: segment
  attach: seg6.back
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
- name: seg8
  use: segment
  attach: seg7.back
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
- name: seg2/left_leg
  use: leg
  type: leg1
  attach: seg2.left
  mirror: true
  links:
  - name: link0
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
      gear: 10
- name: seg5/left_leg
  use: leg
  type: leg2
  attach: seg5.left
  mirror: true
  links:
  - name: link0
    length: 0.1
    radius: 0.025
    pitch: 10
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
      gear: 10
- name: seg8/left_leg
  use: leg
  type: leg2
  attach: seg8.left
  mirror: true
  links:
  - name: link0
    length: 0.1
    radius: 0.025
    pitch: 10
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
      gear: 10
