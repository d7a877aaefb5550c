# Partition of swimmer-6, imported from /tmp/tmp3sxhf607/swimmer-6.xml by `morphogen import`.
# Edit it and import again: morphogen import /tmp/tmp3sxhf607/swimmer-6.xml --out DIR --partition partition.yaml
# Per module: name, type (modules of one type share weights, so they need as many joints, of
# the same kinds, and the same slots), kind, joints (named as in the source file, in slot
# order) and slots (the type's slot names; leave them out to have them derived).
robot: swimmer-6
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
