<mujoco model="worm-6">
  <compiler angle="radian"/>

  <option timestep="0.005" integrator="implicitfast" jacobian="dense"/>

  <size nkey="1"/>

  <default>
    <default class="segment">
      <joint limited="true"/>
      <geom conaffinity="0" rgba="0.35 0.55 0.8 1"/>
      <general ctrlrange="-1 1" ctrllimited="true"/>
    </default>
    <default class="head">
      <joint limited="true"/>
      <geom conaffinity="0" rgba="0.9 0.6 0.2 1"/>
      <general ctrlrange="-1 1" ctrllimited="true"/>
    </default>
  </default>

  <worldbody>
    <body name="seg0" childclass="segment" pos="0 0 0.06">
      <joint name="seg0/root" class="main" type="free"/>
      <geom name="seg0/geom" size="0.05 0.1" quat="0.707107 0 0.707107 0" type="capsule" density="600"/>
      <geom name="seg0/head" class="head" size="0.06" pos="0.186 0 0" density="400"/>
      <body name="seg1" pos="-0.34 0 0">
        <joint name="seg1/yaw" range="-0.523599 0.523599" armature="0.01" damping="0.5" pos="0.17 0 0"/>
        <joint name="seg1/pitch" range="-0.349066 0.349066" armature="0.01" damping="0.5" pos="0.17 0 0" axis="0 1 0"/>
        <geom name="seg1/geom" size="0.05 0.1" quat="0.707107 0 0.707107 0" type="capsule" density="600"/>
        <body name="seg2" pos="-0.34 0 0">
          <joint name="seg2/yaw" range="-0.523599 0.523599" armature="0.01" damping="0.5" pos="0.17 0 0"/>
          <joint name="seg2/pitch" range="-0.349066 0.349066" armature="0.01" damping="0.5" pos="0.17 0 0" axis="0 1 0"/>
          <geom name="seg2/geom" size="0.05 0.1" quat="0.707107 0 0.707107 0" type="capsule" density="600"/>
          <body name="seg3" pos="-0.34 0 0">
            <joint name="seg3/yaw" range="-0.523599 0.523599" armature="0.01" damping="0.5" pos="0.17 0 0"/>
            <joint name="seg3/pitch" range="-0.349066 0.349066" armature="0.01" damping="0.5" pos="0.17 0 0" axis="0 1 0"/>
            <geom name="seg3/geom" size="0.05 0.1" quat="0.707107 0 0.707107 0" type="capsule" density="600"/>
            <body name="seg4" pos="-0.34 0 0">
              <joint name="seg4/yaw" range="-0.523599 0.523599" armature="0.01" damping="0.5" pos="0.17 0 0"/>
              <joint name="seg4/pitch" range="-0.349066 0.349066" armature="0.01" damping="0.5" pos="0.17 0 0" axis="0 1 0"/>
              <geom name="seg4/geom" size="0.05 0.1" quat="0.707107 0 0.707107 0" type="capsule" density="600"/>
              <body name="seg5" pos="-0.34 0 0">
                <joint name="seg5/yaw" range="-0.523599 0.523599" armature="0.01" damping="0.5" pos="0.17 0 0"/>
                <joint name="seg5/pitch" range="-0.349066 0.349066" armature="0.01" damping="0.5" pos="0.17 0 0" axis="0 1 0"/>
                <geom name="seg5/geom" size="0.05 0.1" quat="0.707107 0 0.707107 0" type="capsule" density="600"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="seg1/yaw" class="segment" joint="seg1/yaw" gear="15"/>
    <general name="seg1/pitch" class="segment" joint="seg1/pitch" gear="15"/>
    <general name="seg2/yaw" class="segment" joint="seg2/yaw" gear="15"/>
    <general name="seg2/pitch" class="segment" joint="seg2/pitch" gear="15"/>
    <general name="seg3/yaw" class="segment" joint="seg3/yaw" gear="15"/>
    <general name="seg3/pitch" class="segment" joint="seg3/pitch" gear="15"/>
    <general name="seg4/yaw" class="segment" joint="seg4/yaw" gear="15"/>
    <general name="seg4/pitch" class="segment" joint="seg4/pitch" gear="15"/>
    <general name="seg5/yaw" class="segment" joint="seg5/yaw" gear="15"/>
    <general name="seg5/pitch" class="segment" joint="seg5/pitch" gear="15"/>
  </actuator>

  <keyframe>
    <key name="home"/>
  </keyframe>
</mujoco>
