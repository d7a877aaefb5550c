# Partition of swimmer-12, imported from /tmp/tmp3sxhf607/swimmer-12.xml by `morphogen import`.
# Edit it and import again: morphogen import /tmp/tmp3sxhf607/swimmer-12.xml --out DIR --partition partition.yaml
# Per module: name, type (modules of one type share weights, so they need as many joints, of
# the same kinds, and the same slots), kind, joints (named as in the source file, in slot
# order) and slots (the type's slot names; leave them out to have them derived).
robot: swimmer-12
modules:
- name: segment_0
  type: segment
  kind: body
  joints: [joint_0]
  slots: [joint]
- name: segment_1
  type: segment
  kind: body
  joints: [joint_1]
  slots: [joint]
- name: segment_2
  type: segment
  kind: body
  joints: [joint_2]
  slots: [joint]
- name: segment_3
  type: segment
  kind: body
  joints: [joint_3]
  slots: [joint]
- name: segment_4
  type: segment
  kind: body
  joints: [joint_4]
  slots: [joint]
- name: segment_5
  type: segment
  kind: body
  joints: [joint_5]
  slots: [joint]
- name: segment_6
  type: segment
  kind: body
  joints: [joint_6]
  slots: [joint]
- name: segment_7
  type: segment
  kind: body
  joints: [joint_7]
  slots: [joint]
- name: segment_8
  type: segment
  kind: body
  joints: [joint_8]
  slots: [joint]
- name: segment_9
  type: segment
  kind: body
  joints: [joint_9]
  slots: [joint]
- name: segment_10
  type: segment
  kind: body
  joints: [joint_10]
  slots: [joint]
