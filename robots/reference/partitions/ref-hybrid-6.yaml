# The reference's modules of hybrid-6 (rank_*.json of MeganTj/MeMo), in these joints' names
robot: ref-hybrid-6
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
  type: body3
  kind: body
  joints:
  - seg3/yaw
  - seg4/yaw
  - seg5/yaw
  slots:
  - yaw0
  - yaw1
  - yaw2
- name: body1
  type: body3
  kind: body
  joints:
  - seg6/yaw
  - seg7/yaw
  - seg8/yaw
  slots:
  - yaw0
  - yaw1
  - yaw2
- name: seg5/left_leg
  type: leg5
  kind: leg
  joints:
  - seg5/left_leg/swing
  - seg5/left_leg/roll0
  - seg5/left_leg/roll1
  - seg5/left_leg/swing1
  - seg5/left_leg/lift
- name: seg5/right_leg
  type: leg5
  kind: leg
  joints:
  - seg5/right_leg/swing
  - seg5/right_leg/roll0
  - seg5/right_leg/roll1
  - seg5/right_leg/swing1
  - seg5/right_leg/lift
- name: seg8/left_leg
  type: leg5
  kind: leg
  joints:
  - seg8/left_leg/swing
  - seg8/left_leg/roll0
  - seg8/left_leg/roll1
  - seg8/left_leg/swing1
  - seg8/left_leg/lift
- name: seg8/right_leg
  type: leg5
  kind: leg
  joints:
  - seg8/right_leg/swing
  - seg8/right_leg/roll0
  - seg8/right_leg/roll1
  - seg8/right_leg/swing1
  - seg8/right_leg/lift
