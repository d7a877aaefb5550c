<mujoco model="claw-5">
  <compiler angle="radian"/>

  <option timestep="0.005" integrator="implicitfast" jacobian="dense"/>

  <size nkey="1"/>

  <default>
    <default class="arm">
      <joint limited="true"/>
      <geom conaffinity="0" rgba="0.5 0.5 0.55 1"/>
      <general ctrlrange="-1 1" ctrllimited="true"/>
    </default>
    <default class="palm">
      <joint limited="true"/>
      <geom conaffinity="0" rgba="0.4 0.4 0.45 1"/>
      <general ctrlrange="-1 1" ctrllimited="true"/>
    </default>
    <default class="finger">
      <joint limited="true"/>
      <geom conaffinity="0" rgba="0.85 0.45 0.25 1"/>
      <general ctrlrange="-1 1" ctrllimited="true"/>
    </default>
  </default>

  <worldbody>
    <body name="arm" childclass="arm" pos="0 0 0.45" gravcomp="1">
      <joint name="arm/lift" type="slide" range="-0.25 0.1" armature="0.01" damping="5"/>
      <geom name="arm/rod" size="0.015 0.05" pos="0 0 0.05" type="cylinder" density="500"/>
      <body name="palm" childclass="palm" gravcomp="1">
        <geom name="palm/geom" size="0.06 0.01" type="cylinder" density="800"/>
        <body name="finger0/proximal" childclass="finger" pos="0.06 0 -0.01" gravcomp="1">
          <joint name="finger0/base" range="-0.523599 1.0472" armature="0.01" damping="0.1" axis="0 1 0"/>
          <geom name="finger0/proximal" size="0.012 0.035" pos="0.0303109 0 -0.0175" quat="0.866025 0 -0.5 0" type="capsule" density="500"/>
          <body name="finger0/distal" pos="0.0606218 0 -0.035" gravcomp="1">
            <joint name="finger0/tip" range="-0.174533 1.39626" armature="0.01" damping="0.1" axis="0 1 0"/>
            <geom name="finger0/distal" size="0.01 0.03" pos="0.00520945 0 -0.0295442" quat="0.996195 0 -0.0871557 0" type="capsule" density="500"/>
          </body>
        </body>
        <body name="finger1/proximal" childclass="finger" pos="0.018541 0.0570634 -0.01" quat="0.809017 0 0 0.587785" gravcomp="1">
          <joint name="finger1/base" range="-0.523599 1.0472" armature="0.01" damping="0.1" axis="0 1 0"/>
          <geom name="finger1/proximal" size="0.012 0.035" pos="0.0303109 0 -0.0175" quat="0.866025 0 -0.5 0" type="capsule" density="500"/>
          <body name="finger1/distal" pos="0.0606218 0 -0.035" gravcomp="1">
            <joint name="finger1/tip" range="-0.174533 1.39626" armature="0.01" damping="0.1" axis="0 1 0"/>
            <geom name="finger1/distal" size="0.01 0.03" pos="0.00520945 0 -0.0295442" quat="0.996195 0 -0.0871557 0" type="capsule" density="500"/>
          </body>
        </body>
        <body name="finger2/proximal" childclass="finger" pos="-0.048541 0.0352671 -0.01" quat="0.309017 0 0 0.951057" gravcomp="1">
          <joint name="finger2/base" range="-0.523599 1.0472" armature="0.01" damping="0.1" axis="0 1 0"/>
          <geom name="finger2/proximal" size="0.012 0.035" pos="0.0303109 0 -0.0175" quat="0.866025 0 -0.5 0" type="capsule" density="500"/>
          <body name="finger2/distal" pos="0.0606218 0 -0.035" gravcomp="1">
            <joint name="finger2/tip" range="-0.174533 1.39626" armature="0.01" damping="0.1" axis="0 1 0"/>
            <geom name="finger2/distal" size="0.01 0.03" pos="0.00520945 0 -0.0295442" quat="0.996195 0 -0.0871557 0" type="capsule" density="500"/>
          </body>
        </body>
        <body name="finger3/proximal" childclass="finger" pos="-0.048541 -0.0352671 -0.01" quat="-0.309017 0 0 0.951057" gravcomp="1">
          <joint name="finger3/base" range="-0.523599 1.0472" armature="0.01" damping="0.1" axis="0 1 0"/>
          <geom name="finger3/proximal" size="0.012 0.035" pos="0.0303109 0 -0.0175" quat="0.866025 0 -0.5 0" type="capsule" density="500"/>
          <body name="finger3/distal" pos="0.0606218 0 -0.035" gravcomp="1">
            <joint name="finger3/tip" range="-0.174533 1.39626" armature="0.01" damping="0.1" axis="0 1 0"/>
            <geom name="finger3/distal" size="0.01 0.03" pos="0.00520945 0 -0.0295442" quat="0.996195 0 -0.0871557 0" type="capsule" density="500"/>
          </body>
        </body>
        <body name="finger4/proximal" childclass="finger" pos="0.018541 -0.0570634 -0.01" quat="-0.809017 0 0 0.587785" gravcomp="1">
          <joint name="finger4/base" range="-0.523599 1.0472" armature="0.01" damping="0.1" axis="0 1 0"/>
          <geom name="finger4/proximal" size="0.012 0.035" pos="0.0303109 0 -0.0175" quat="0.866025 0 -0.5 0" type="capsule" density="500"/>
          <body name="finger4/distal" pos="0.0606218 0 -0.035" gravcomp="1">
            <joint name="finger4/tip" range="-0.174533 1.39626" armature="0.01" damping="0.1" axis="0 1 0"/>
            <geom name="finger4/distal" size="0.01 0.03" pos="0.00520945 0 -0.0295442" quat="0.996195 0 -0.0871557 0" type="capsule" density="500"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="arm/lift" class="arm" joint="arm/lift" ctrlrange="-0.25 0.1" input="pos" biastype="affine" gainprm="330" biasprm="0 -330 -22.4041"/>
    <general name="finger0/base" class="finger" joint="finger0/base" ctrlrange="-0.523599 1.0472" input="pos" biastype="affine" gainprm="25" biasprm="0 -25 -1.00674"/>
    <general name="finger0/tip" class="finger" joint="finger0/tip" ctrlrange="-0.174533 1.39626" input="pos" biastype="affine" gainprm="17" biasprm="0 -17 -0.825271"/>
    <general name="finger1/base" class="finger" joint="finger1/base" ctrlrange="-0.523599 1.0472" input="pos" biastype="affine" gainprm="25" biasprm="0 -25 -1.00674"/>
    <general name="finger1/tip" class="finger" joint="finger1/tip" ctrlrange="-0.174533 1.39626" input="pos" biastype="affine" gainprm="17" biasprm="0 -17 -0.825271"/>
    <general name="finger2/base" class="finger" joint="finger2/base" ctrlrange="-0.523599 1.0472" input="pos" biastype="affine" gainprm="25" biasprm="0 -25 -1.00674"/>
    <general name="finger2/tip" class="finger" joint="finger2/tip" ctrlrange="-0.174533 1.39626" input="pos" biastype="affine" gainprm="17" biasprm="0 -17 -0.825271"/>
    <general name="finger3/base" class="finger" joint="finger3/base" ctrlrange="-0.523599 1.0472" input="pos" biastype="affine" gainprm="25" biasprm="0 -25 -1.00674"/>
    <general name="finger3/tip" class="finger" joint="finger3/tip" ctrlrange="-0.174533 1.39626" input="pos" biastype="affine" gainprm="17" biasprm="0 -17 -0.825271"/>
    <general name="finger4/base" class="finger" joint="finger4/base" ctrlrange="-0.523599 1.0472" input="pos" biastype="affine" gainprm="25" biasprm="0 -25 -1.00674"/>
    <general name="finger4/tip" class="finger" joint="finger4/tip" ctrlrange="-0.174533 1.39626" input="pos" biastype="affine" gainprm="17" biasprm="0 -17 -0.825271"/>
  </actuator>

  <keyframe>
    <key name="home"/>
  </keyframe>
</mujoco>
