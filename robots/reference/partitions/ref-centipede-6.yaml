# The reference's modules of centipede-6 (rank_*.json of MeganTj/MeMo), in these joints' names
robot: ref-centipede-6
modules:
- name: body0
  type: body2
  kind: body
  joints:
  - seg1/yaw
  - seg2/yaw
  slots:
  - yaw0
  - yaw1
- name: body1
  type: body2
  kind: body
  joints:
  - seg3/yaw
  - seg4/yaw
  slots:
  - yaw0
  - yaw1
- name: seg0/left_leg
  type: leg5
  kind: leg
  joints:
  - seg0/left_leg/swing
  - seg0/left_leg/roll0
  - seg0/left_leg/roll1
  - seg0/left_leg/swing1
  - seg0/left_leg/lift
- name: seg0/right_leg
  type: leg5
  kind: leg
  joints:
  - seg0/right_leg/swing
  - seg0/right_leg/roll0
  - seg0/right_leg/roll1
  - seg0/right_leg/swing1
  - seg0/right_leg/lift
- name: seg2/left_leg
  type: leg5
  kind: leg
  joints:
  - seg2/left_leg/swing
  - seg2/left_leg/roll0
  - seg2/left_leg/roll1
  - seg2/left_leg/swing1
  - seg2/left_leg/lift
- name: seg2/right_leg
  type: leg5
  kind: leg
  joints:
  - seg2/right_leg/swing
  - seg2/right_leg/roll0
  - seg2/right_leg/roll1
  - seg2/right_leg/swing1
  - seg2/right_leg/lift
- name: seg4/left_leg
  type: leg5
  kind: leg
  joints:
  - seg4/left_leg/swing
  - seg4/left_leg/roll0
  - seg4/left_leg/roll1
  - seg4/left_leg/swing1
  - seg4/left_leg/lift
- name: seg4/right_leg
  type: leg5
  kind: leg
  joints:
  - seg4/right_leg/swing
  - seg4/right_leg/roll0
  - seg4/right_leg/roll1
  - seg4/right_leg/swing1
  - seg4/right_leg/lift
