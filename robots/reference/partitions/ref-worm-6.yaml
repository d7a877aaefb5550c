# The reference's modules of worm-6 (rank_*.json of MeganTj/MeMo), in these joints' names
robot: ref-worm-6
modules:
- name: head0
  type: head
  kind: body
  joints:
  - seg1/yaw
  - seg2/yaw
  - seg2/left_leg/lift
  - seg2/right_leg/lift
  slots:
  - yaw0
  - yaw1
  - left_lift
  - right_lift
- name: body0
  type: worm_unit
  kind: body
  joints:
  - seg3/yaw
  - seg4/yaw
  - seg5/yaw
  - seg5/left_leg/swing
  - seg5/right_leg/swing
  - seg5/left_leg/lift
  - seg5/right_leg/lift
  slots:
  - yaw0
  - yaw1
  - yaw2
  - left_swing
  - right_swing
  - left_lift
  - right_lift
- name: body1
  type: worm_unit
  kind: body
  joints:
  - seg6/yaw
  - seg7/yaw
  - seg8/yaw
  - seg8/left_leg/swing
  - seg8/right_leg/swing
  - seg8/left_leg/lift
  - seg8/right_leg/lift
  slots:
  - yaw0
  - yaw1
  - yaw2
  - left_swing
  - right_swing
  - left_lift
  - right_lift
