# Partition of ref-centipede-12: robots/reference/partitions/ref-centipede-12.yaml, applied by
# robots/reference/make_reference_robots.py to the tree robots/reference/trees/ref-centipede-12.yaml.
# Per module: name, type (modules of one type share weights, so they need as many joints, of
# the same kinds, and the same slots), kind, joints (named as in the source file, in slot
# order) and slots (the type's slot names; leave them out to have them derived).
robot: ref-centipede-12
modules:
- name: body0
  type: body2
  kind: body
  joints: [seg1/yaw, seg2/yaw]
  slots: [yaw0, yaw1]
- name: body1
  type: body2
  kind: body
  joints: [seg3/yaw, seg4/yaw]
  slots: [yaw0, yaw1]
- name: body2
  type: body2
  kind: body
  joints: [seg5/yaw, seg6/yaw]
  slots: [yaw0, yaw1]
- name: body3
  type: body2
  kind: body
  joints: [seg7/yaw, seg8/yaw]
  slots: [yaw0, yaw1]
- name: body4
  type: body2
  kind: body
  joints: [seg9/yaw, seg10/yaw]
  slots: [yaw0, yaw1]
- name: seg0/left_leg
  type: leg5
  kind: leg
  joints: [seg0/left_leg/swing, seg0/left_leg/roll0, seg0/left_leg/roll1, seg0/left_leg/swing1, seg0/left_leg/lift]
  slots: [swing, roll0, roll1, swing1, lift]
- name: seg0/right_leg
  type: leg5
  kind: leg
  joints: [seg0/right_leg/swing, seg0/right_leg/roll0, seg0/right_leg/roll1, seg0/right_leg/swing1, seg0/right_leg/lift]
  slots: [swing, roll0, roll1, swing1, lift]
- name: seg2/left_leg
  type: leg5
  kind: leg
  joints: [seg2/left_leg/swing, seg2/left_leg/roll0, seg2/left_leg/roll1, seg2/left_leg/swing1, seg2/left_leg/lift]
  slots: [swing, roll0, roll1, swing1, lift]
- name: seg2/right_leg
  type: leg5
  kind: leg
  joints: [seg2/right_leg/swing, seg2/right_leg/roll0, seg2/right_leg/roll1, seg2/right_leg/swing1, seg2/right_leg/lift]
  slots: [swing, roll0, roll1, swing1, lift]
- name: seg4/left_leg
  type: leg5
  kind: leg
  joints: [seg4/left_leg/swing, seg4/left_leg/roll0, seg4/left_leg/roll1, seg4/left_leg/swing1, seg4/left_leg/lift]
  slots: [swing, roll0, roll1, swing1, lift]
- name: seg4/right_leg
  type: leg5
  kind: leg
  joints: [seg4/right_leg/swing, seg4/right_leg/roll0, seg4/right_leg/roll1, seg4/right_leg/swing1, seg4/right_leg/lift]
  slots: [swing, roll0, roll1, swing1, lift]
- name: seg6/left_leg
  type: leg5
  kind: leg
  joints: [seg6/left_leg/swing, seg6/left_leg/roll0, seg6/left_leg/roll1, seg6/left_leg/swing1, seg6/left_leg/lift]
  slots: [swing, roll0, roll1, swing1, lift]
- name: seg6/right_leg
  type: leg5
  kind: leg
  joints: [seg6/right_leg/swing, seg6/right_leg/roll0, seg6/right_leg/roll1, seg6/right_leg/swing1, seg6/right_leg/lift]
  slots: [swing, roll0, roll1, swing1, lift]
- name: seg8/left_leg
  type: leg5
  kind: leg
  joints: [seg8/left_leg/swing, seg8/left_leg/roll0, seg8/left_leg/roll1, seg8/left_leg/swing1, seg8/left_leg/lift]
  slots: [swing, roll0, roll1, swing1, lift]
- name: seg8/right_leg
  type: leg5
  kind: leg
  joints: [seg8/right_leg/swing, seg8/right_leg/roll0, seg8/right_leg/roll1, seg8/right_leg/swing1, seg8/right_leg/lift]
  slots: [swing, roll0, roll1, swing1, lift]
- name: seg10/left_leg
  type: leg5
  kind: leg
  joints: [seg10/left_leg/swing, seg10/left_leg/roll0, seg10/left_leg/roll1, seg10/left_leg/swing1, seg10/left_leg/lift]
  slots: [swing, roll0, roll1, swing1, lift]
- name: seg10/right_leg
  type: leg5
  kind: leg
  joints: [seg10/right_leg/swing, seg10/right_leg/roll0, seg10/right_leg/roll1, seg10/right_leg/swing1,
    seg10/right_leg/lift]
  slots: [swing, roll0, roll1, swing1, lift]
