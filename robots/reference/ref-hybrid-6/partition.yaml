# Partition of ref-hybrid-6: robots/reference/partitions/ref-hybrid-6.yaml, applied by
# robots/reference/make_reference_robots.py to the tree robots/reference/trees/ref-hybrid-6.yaml.
# Per module: name, type (modules of one type share weights, so they need as many joints, of
# the same kinds, and the same slots), kind, joints (named as in the source file, in slot
# order) and slots (the type's slot names; leave them out to have them derived).
robot: ref-hybrid-6
modules:
- name: head0
  type: head
  kind: body
  joints: [seg1/yaw, seg2/yaw, seg2/left_leg/lift, seg2/right_leg/lift]
  slots: [yaw0, yaw1, left_lift, right_lift]
- name: body0
  type: body3
  kind: body
  joints: [seg3/yaw, seg4/yaw, seg5/yaw]
  slots: [yaw0, yaw1, yaw2]
- name: body1
  type: body3
  kind: body
  joints: [seg6/yaw, seg7/yaw, seg8/yaw]
  slots: [yaw0, yaw1, yaw2]
- name: seg5/left_leg
  type: leg5
  kind: leg
  joints: [seg5/left_leg/swing, seg5/left_leg/roll0, seg5/left_leg/roll1, seg5/left_leg/swing1, seg5/left_leg/lift]
  slots: [swing, roll0, roll1, swing1, lift]
- name: seg5/right_leg
  type: leg5
  kind: leg
  joints: [seg5/right_leg/swing, seg5/right_leg/roll0, seg5/right_leg/roll1, seg5/right_leg/swing1, seg5/right_leg/lift]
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
