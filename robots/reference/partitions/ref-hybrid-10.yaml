# The reference's modules of hybrid-10 (rank_*.json of MeganTj/MeMo), in these joints' names
robot: ref-hybrid-10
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
- name: head1
  type: head
  kind: body
  joints:
  - seg3/yaw
  - seg4/yaw
  - seg4/left_leg/lift
  - seg4/right_leg/lift
  slots:
  - yaw0
  - yaw1
  - left_lift
  - right_lift
- name: body0
  type: body3
  kind: body
  joints:
  - seg5/yaw
  - seg6/yaw
  - seg7/yaw
  slots:
  - yaw0
  - yaw1
  - yaw2
- name: body1
  type: body3
  kind: body
  joints:
  - seg8/yaw
  - seg9/yaw
  - seg10/yaw
  slots:
  - yaw0
  - yaw1
  - yaw2
- name: body2
  type: body3
  kind: body
  joints:
  - seg11/yaw
  - seg12/yaw
  - seg13/yaw
  slots:
  - yaw0
  - yaw1
  - yaw2
- name: seg7/left_leg
  type: leg5
  kind: leg
  joints:
  - seg7/left_leg/swing
  - seg7/left_leg/roll0
  - seg7/left_leg/roll1
  - seg7/left_leg/swing1
  - seg7/left_leg/lift
- name: seg7/right_leg
  type: leg5
  kind: leg
  joints:
  - seg7/right_leg/swing
  - seg7/right_leg/roll0
  - seg7/right_leg/roll1
  - seg7/right_leg/swing1
  - seg7/right_leg/lift
- name: seg10/left_leg
  type: leg5
  kind: leg
  joints:
  - seg10/left_leg/swing
  - seg10/left_leg/roll0
  - seg10/left_leg/roll1
  - seg10/left_leg/swing1
  - seg10/left_leg/lift
- name: seg10/right_leg
  type: leg5
  kind: leg
  joints:
  - seg10/right_leg/swing
  - seg10/right_leg/roll0
  - seg10/right_leg/roll1
  - seg10/right_leg/swing1
  - seg10/right_leg/lift
- name: seg13/left_leg
  type: leg5
  kind: leg
  joints:
  - seg13/left_leg/swing
  - seg13/left_leg/roll0
  - seg13/left_leg/roll1
  - seg13/left_leg/swing1
  - seg13/left_leg/lift
- name: seg13/right_leg
  type: leg5
  kind: leg
  joints:
  - seg13/right_leg/swing
  - seg13/right_leg/roll0
  - seg13/right_leg/roll1
  - seg13/right_leg/swing1
  - seg13/right_leg/lift
