<mujoco model="swimmer-12">
  <compiler angle="radian"/>

  <option density="3000">
    <flag contact="disable"/>
  </option>

  <size nkey="1"/>

  <visual>
    <quality shadowsize="2048"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.8 0.8 0.8" specular="0.1 0.1 0.1"/>
  </visual>

  <default>
    <general ctrlrange="-1 1" ctrllimited="true" gear="0.0005"/>
    <default class="swimmer">
      <joint solreflimit="0.05" solimplimit="0 0.8 0.1" armature="1e-06" pos="0 -0.05 0" limited="true"/>
      <site size="0.01 0.005 0.005" rgba="0 0 0 0"/>
      <default class="inertial">
        <geom size="0.001 0.05 0.01" type="box" rgba="0 0 0 0"/>
      </default>
      <default class="visual">
        <geom size="0.01 0 0" type="capsule" material="self"/>
      </default>
    </default>
    <default class="free">
      <joint limited="false"/>
    </default>
  </default>

  <asset>
    <material name="self" rgba="0.7 0.5 0.3 1"/>
    <material name="effector" rgba="0.7 0.4 0.2 1"/>
    <material name="eye" rgba="0 0.2 1 1"/>
  </asset>

  <worldbody>
    <body name="head" childclass="swimmer" pos="0 0 0.05">
      <frame quat="0.707107 0 0 0.707107">
        <joint name="rootx" class="free" type="slide" pos="0 -0.05 0" axis="1 0 0"/>
        <joint name="rooty" class="free" type="slide" pos="0 -0.05 0" axis="0 1 0"/>
        <joint name="rootz" class="free" pos="0 -0.05 0"/>
        <geom name="head" size="0.02 0.04 0.017" pos="0 -0.022 0" type="ellipsoid" mass="0" material="self"/>
        <geom name="nose" size="0.004" pos="0 -0.06 0" mass="0" material="effector"/>
        <geom name="eyes" size="0.004 0.006" pos="0 -0.054 0.005" quat="0.707107 0 -0.707107 0" type="capsule" mass="0" material="eye"/>
        <geom name="inertial" class="inertial" mass="0.01"/>
        <geom name="visual" class="visual" size="0.01 0.05" quat="0.707107 0.707107 0 0" mass="0"/>
        <site name="head"/>
        <camera name="tracking1" quat="0.92388 0.382683 0 0" pos="0 -0.4 1" mode="trackcom" fovy="60"/>
        <camera name="tracking2" quat="0.567307 0.422094 -0.422094 -0.567307" pos="-1.8 1 0.3" mode="trackcom" fovy="60"/>
        <camera name="eyes" quat="0 0 0.707107 0.707107" pos="0 -0.058 0.005"/>
        <light name="light_1" pos="0 0 1.5" diffuse="0.8 0.8 0.8"/>
        <body name="segment_0" pos="0 0.1 0">
          <joint name="segment_0/joint" range="-0.523599 0.523599"/>
          <geom name="visual_0" class="visual" size="0.01 0.05" quat="0.707107 0.707107 0 0" mass="0"/>
          <geom name="inertial_0" class="inertial" mass="0.01"/>
          <site name="site_0"/>
          <body name="segment_1" pos="0 0.1 0">
            <joint name="segment_1/joint" range="-0.523599 0.523599"/>
            <geom name="visual_1" class="visual" size="0.01 0.05" quat="0.707107 0.707107 0 0" mass="0"/>
            <geom name="inertial_1" class="inertial" mass="0.01"/>
            <site name="site_1"/>
            <body name="segment_2" pos="0 0.1 0">
              <joint name="segment_2/joint" range="-0.523599 0.523599"/>
              <geom name="visual_2" class="visual" size="0.01 0.05" quat="0.707107 0.707107 0 0" mass="0"/>
              <geom name="inertial_2" class="inertial" mass="0.01"/>
              <site name="site_2"/>
              <body name="segment_3" pos="0 0.1 0">
                <joint name="segment_3/joint" range="-0.523599 0.523599"/>
                <geom name="visual_3" class="visual" size="0.01 0.05" quat="0.707107 0.707107 0 0" mass="0"/>
                <geom name="inertial_3" class="inertial" mass="0.01"/>
                <site name="site_3"/>
                <body name="segment_4" pos="0 0.1 0">
                  <joint name="segment_4/joint" range="-0.523599 0.523599"/>
                  <geom name="visual_4" class="visual" size="0.01 0.05" quat="0.707107 0.707107 0 0" mass="0"/>
                  <geom name="inertial_4" class="inertial" mass="0.01"/>
                  <site name="site_4"/>
                  <body name="segment_5" pos="0 0.1 0">
                    <joint name="segment_5/joint" range="-0.523599 0.523599"/>
                    <geom name="visual_5" class="visual" size="0.01 0.05" quat="0.707107 0.707107 0 0" mass="0"/>
                    <geom name="inertial_5" class="inertial" mass="0.01"/>
                    <site name="site_5"/>
                    <body name="segment_6" pos="0 0.1 0">
                      <joint name="segment_6/joint" range="-0.523599 0.523599"/>
                      <geom name="visual_6" class="visual" size="0.01 0.05" quat="0.707107 0.707107 0 0" mass="0"/>
                      <geom name="inertial_6" class="inertial" mass="0.01"/>
                      <site name="site_6"/>
                      <body name="segment_7" pos="0 0.1 0">
                        <joint name="segment_7/joint" range="-0.523599 0.523599"/>
                        <geom name="visual_7" class="visual" size="0.01 0.05" quat="0.707107 0.707107 0 0" mass="0"/>
                        <geom name="inertial_7" class="inertial" mass="0.01"/>
                        <site name="site_7"/>
                        <body name="segment_8" pos="0 0.1 0">
                          <joint name="segment_8/joint" range="-0.523599 0.523599"/>
                          <geom name="visual_8" class="visual" size="0.01 0.05" quat="0.707107 0.707107 0 0" mass="0"/>
                          <geom name="inertial_8" class="inertial" mass="0.01"/>
                          <site name="site_8"/>
                          <body name="segment_9" pos="0 0.1 0">
                            <joint name="segment_9/joint" range="-0.523599 0.523599"/>
                            <geom name="visual_9" class="visual" size="0.01 0.05" quat="0.707107 0.707107 0 0" mass="0"/>
                            <geom name="inertial_9" class="inertial" mass="0.01"/>
                            <site name="site_9"/>
                            <body name="segment_10" pos="0 0.1 0">
                              <joint name="segment_10/joint" range="-0.523599 0.523599"/>
                              <geom name="visual_10" class="visual" size="0.01 0.05" quat="0.707107 0.707107 0 0" mass="0"/>
                              <geom name="inertial_10" class="inertial" mass="0.01"/>
                              <site name="site_10"/>
                            </body>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </frame>
    </body>
  </worldbody>

  <actuator>
    <general name="motor_0" joint="segment_0/joint"/>
    <general name="motor_1" joint="segment_1/joint"/>
    <general name="motor_2" joint="segment_2/joint"/>
    <general name="motor_3" joint="segment_3/joint"/>
    <general name="motor_4" joint="segment_4/joint"/>
    <general name="motor_5" joint="segment_5/joint"/>
    <general name="motor_6" joint="segment_6/joint"/>
    <general name="motor_7" joint="segment_7/joint"/>
    <general name="motor_8" joint="segment_8/joint"/>
    <general name="motor_9" joint="segment_9/joint"/>
    <general name="motor_10" joint="segment_10/joint"/>
  </actuator>

  <sensor>
    <framepos objtype="geom" objname="nose" name="nose_pos"/>
    <framexaxis objtype="xbody" objname="head" name="head_xaxis"/>
    <frameyaxis objtype="xbody" objname="head" name="head_yaxis"/>
    <velocimeter site="head" name="head_vel"/>
    <gyro site="head" name="head_gyro"/>
    <velocimeter site="site_0" name="velocimeter_0"/>
    <gyro site="site_0" name="gyro_0"/>
    <velocimeter site="site_1" name="velocimeter_1"/>
    <gyro site="site_1" name="gyro_1"/>
    <velocimeter site="site_2" name="velocimeter_2"/>
    <gyro site="site_2" name="gyro_2"/>
    <velocimeter site="site_3" name="velocimeter_3"/>
    <gyro site="site_3" name="gyro_3"/>
    <velocimeter site="site_4" name="velocimeter_4"/>
    <gyro site="site_4" name="gyro_4"/>
    <velocimeter site="site_5" name="velocimeter_5"/>
    <gyro site="site_5" name="gyro_5"/>
    <velocimeter site="site_6" name="velocimeter_6"/>
    <gyro site="site_6" name="gyro_6"/>
    <velocimeter site="site_7" name="velocimeter_7"/>
    <gyro site="site_7" name="gyro_7"/>
    <velocimeter site="site_8" name="velocimeter_8"/>
    <gyro site="site_8" name="gyro_8"/>
    <velocimeter site="site_9" name="velocimeter_9"/>
    <gyro site="site_9" name="gyro_9"/>
    <velocimeter site="site_10" name="velocimeter_10"/>
    <gyro site="site_10" name="gyro_10"/>
  </sensor>

  <keyframe>
    <key name="home"/>
  </keyframe>
</mujoco>
