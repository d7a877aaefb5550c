# Partition of ref-worm-10: robots/reference/partitions/ref-worm-10.yaml, applied by
# robots/reference/make_reference_robots.py to the tree robots/reference/trees/ref-worm-10.yaml.
# Per module: name, type (modules of one type share weights, so they need as many joints, of
# the same kinds, and the same slots), kind, joints (named as in the source file, in slot
# order) and slots (the type's slot names; leave them out to have them derived).
robot: ref-worm-10
modules:
- name: head0
  type: head
  kind: body
  joints: [seg1/yaw, seg2/yaw, seg2/left_leg/lift, seg2/right_leg/lift]
  slots: [yaw0, yaw1, left_lift, right_lift]
- name: body0
  type: worm_unit
  kind: body
  joints: [seg3/yaw, seg4/yaw, seg5/yaw, seg5/left_leg/swing, seg5/right_leg/swing, seg5/left_leg/lift,
    seg5/right_leg/lift]
  slots: [yaw0, yaw1, yaw2, left_swing, right_swing, left_lift, right_lift]
- name: body1
  type: worm_unit
  kind: body
  joints: [seg6/yaw, seg7/yaw, seg8/yaw, seg8/left_leg/swing, seg8/right_leg/swing, seg8/left_leg/lift,
    seg8/right_leg/lift]
  slots: [yaw0, yaw1, yaw2, left_swing, right_swing, left_lift, right_lift]
- name: body2
  type: worm_unit
  kind: body
  joints: [seg9/yaw, seg10/yaw, seg11/yaw, seg11/left_leg/swing, seg11/right_leg/swing, seg11/left_leg/lift,
    seg11/right_leg/lift]
  slots: [yaw0, yaw1, yaw2, left_swing, right_swing, left_lift, right_lift]
- name: body3
  type: worm_unit
  kind: body
  joints: [seg12/yaw, seg13/yaw, seg14/yaw, seg14/left_leg/swing, seg14/right_leg/swing, seg14/left_leg/lift,
    seg14/right_leg/lift]
  slots: [yaw0, yaw1, yaw2, left_swing, right_swing, left_lift, right_lift]
