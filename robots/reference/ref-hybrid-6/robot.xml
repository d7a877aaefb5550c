<mujoco model="ref-hybrid-6">
  <compiler angle="radian"/>

  <option timestep="0.005" integrator="implicitfast" jacobian="sparse"/>

  <size nkey="1"/>

  <default>
    <default class="segment">
      <joint limited="true"/>
      <geom conaffinity="0" rgba="0.35 0.55 0.8 1"/>
      <general ctrlrange="-1 1" ctrllimited="true"/>
    </default>
    <default class="leg">
      <joint limited="true"/>
      <geom conaffinity="0" rgba="0.8 0.35 0.3 1"/>
      <general ctrlrange="-1 1" ctrllimited="true"/>
    </default>
  </default>

  <worldbody>
    <body name="seg0" childclass="segment" pos="0 0 0.306686">
      <joint name="seg0/root" class="main" type="free"/>
      <geom name="seg0/geom" size="0.045 0.06" quat="0.707107 0 0.707107 0" type="capsule" density="600"/>
      <body name="seg1" pos="-0.23 0 0">
        <joint name="head0/yaw0" range="-0.523599 0.523599" armature="0.01" damping="0.5" pos="0.115 0 0"/>
        <geom name="seg1/geom" size="0.045 0.06" quat="0.707107 0 0.707107 0" type="capsule" density="600"/>
        <body name="seg2" pos="-0.23 0 0">
          <joint name="head0/yaw1" range="-0.523599 0.523599" armature="0.01" damping="0.5" pos="0.115 0 0"/>
          <geom name="seg2/geom" size="0.045 0.06" quat="0.707107 0 0.707107 0" type="capsule" density="600"/>
          <body name="seg3" pos="-0.23 0 0">
            <joint name="body0/yaw0" range="-0.523599 0.523599" armature="0.01" damping="0.5" pos="0.115 0 0"/>
            <geom name="seg3/geom" size="0.045 0.06" quat="0.707107 0 0.707107 0" type="capsule" density="600"/>
            <body name="seg4" pos="-0.23 0 0">
              <joint name="body0/yaw1" range="-0.523599 0.523599" armature="0.01" damping="0.5" pos="0.115 0 0"/>
              <geom name="seg4/geom" size="0.045 0.06" quat="0.707107 0 0.707107 0" type="capsule" density="600"/>
              <body name="seg5" pos="-0.23 0 0">
                <joint name="body0/yaw2" range="-0.523599 0.523599" armature="0.01" damping="0.5" pos="0.115 0 0"/>
                <geom name="seg5/geom" size="0.045 0.06" quat="0.707107 0 0.707107 0" type="capsule" density="600"/>
                <body name="seg6" pos="-0.23 0 0">
                  <joint name="body1/yaw0" range="-0.523599 0.523599" armature="0.01" damping="0.5" pos="0.115 0 0"/>
                  <geom name="seg6/geom" size="0.045 0.06" quat="0.707107 0 0.707107 0" type="capsule" density="600"/>
                  <body name="seg7" pos="-0.23 0 0">
                    <joint name="body1/yaw1" range="-0.523599 0.523599" armature="0.01" damping="0.5" pos="0.115 0 0"/>
                    <geom name="seg7/geom" size="0.045 0.06" quat="0.707107 0 0.707107 0" type="capsule" density="600"/>
                    <body name="seg8" pos="-0.23 0 0">
                      <joint name="body1/yaw2" range="-0.523599 0.523599" armature="0.01" damping="0.5" pos="0.115 0 0"/>
                      <geom name="seg8/geom" size="0.045 0.06" quat="0.707107 0 0.707107 0" type="capsule" density="600"/>
                      <body name="seg8/left_leg/link0" childclass="leg" pos="0 0.045 0">
                        <joint name="seg8/left_leg/swing" range="-0.698132 0.698132" armature="0.01" damping="0.5"/>
                        <geom name="seg8/left_leg/link0" size="0.025 0.075" pos="0 0.075 0" quat="0.707107 0.707107 0 0" type="capsule"/>
                        <body name="seg8/left_leg/link1" pos="0 0.15 0">
                          <joint name="seg8/left_leg/roll0" range="-0.698132 0.698132" armature="0.01" damping="0.5" axis="1 0 0"/>
                          <geom name="seg8/left_leg/link1" size="0.025 0.05" pos="0 0.0469846 -0.017101" quat="0.819152 0.573576 0 0" type="capsule"/>
                          <body name="seg8/left_leg/link2" pos="0 0.0939693 -0.034202">
                            <joint name="seg8/left_leg/roll1" range="-0.698132 0.698132" armature="0.01" damping="0.5" axis="1 0 0"/>
                            <geom name="seg8/left_leg/link2" size="0.025 0.05" pos="0 0.0383022 -0.0321394" quat="0.906308 0.422618 0 0" type="capsule"/>
                            <body name="seg8/left_leg/link3" pos="0 0.0766044 -0.0642788">
                              <joint name="seg8/left_leg/swing1" range="-0.698132 0.698132" armature="0.01" damping="0.5"/>
                              <geom name="seg8/left_leg/link3" size="0.025 0.05" pos="0 0.025 -0.0433013" quat="0.965926 0.258819 0 0" type="capsule"/>
                              <body name="seg8/left_leg/link4" pos="0 0.05 -0.0866025">
                                <joint name="seg8/left_leg/lift" range="-0.698132 0.698132" armature="0.01" damping="0.5" axis="1 0 0"/>
                                <geom name="seg8/left_leg/link4" size="0.025 0.05" pos="0 0.025 -0.0433013" quat="0.965926 0.258819 0 0" type="capsule"/>
                              </body>
                            </body>
                          </body>
                        </body>
                      </body>
                      <body name="seg8/right_leg/link0" childclass="leg" pos="0 -0.045 0">
                        <joint name="seg8/right_leg/swing" range="-0.698132 0.698132" armature="0.01" damping="0.5" axis="0 0 -1"/>
                        <geom name="seg8/right_leg/link0" size="0.025 0.075" pos="0 -0.075 0" quat="0.707107 -0.707107 0 0" type="capsule"/>
                        <body name="seg8/right_leg/link1" pos="0 -0.15 0">
                          <joint name="seg8/right_leg/roll0" range="-0.698132 0.698132" armature="0.01" damping="0.5" axis="-1 0 0"/>
                          <geom name="seg8/right_leg/link1" size="0.025 0.05" pos="0 -0.0469846 -0.017101" quat="0.819152 -0.573576 0 0" type="capsule"/>
                          <body name="seg8/right_leg/link2" pos="0 -0.0939693 -0.034202">
                            <joint name="seg8/right_leg/roll1" range="-0.698132 0.698132" armature="0.01" damping="0.5" axis="-1 0 0"/>
                            <geom name="seg8/right_leg/link2" size="0.025 0.05" pos="0 -0.0383022 -0.0321394" quat="0.906308 -0.422618 0 0" type="capsule"/>
                            <body name="seg8/right_leg/link3" pos="0 -0.0766044 -0.0642788">
                              <joint name="seg8/right_leg/swing1" range="-0.698132 0.698132" armature="0.01" damping="0.5" axis="0 0 -1"/>
                              <geom name="seg8/right_leg/link3" size="0.025 0.05" pos="0 -0.025 -0.0433013" quat="0.965926 -0.258819 0 0" type="capsule"/>
                              <body name="seg8/right_leg/link4" pos="0 -0.05 -0.0866025">
                                <joint name="seg8/right_leg/lift" range="-0.698132 0.698132" armature="0.01" damping="0.5" axis="-1 0 0"/>
                                <geom name="seg8/right_leg/link4" size="0.025 0.05" pos="0 -0.025 -0.0433013" quat="0.965926 -0.258819 0 0" type="capsule"/>
                              </body>
                            </body>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
                <body name="seg5/left_leg/link0" childclass="leg" pos="0 0.045 0">
                  <joint name="seg5/left_leg/swing" range="-0.698132 0.698132" armature="0.01" damping="0.5"/>
                  <geom name="seg5/left_leg/link0" size="0.025 0.075" pos="0 0.075 0" quat="0.707107 0.707107 0 0" type="capsule"/>
                  <body name="seg5/left_leg/link1" pos="0 0.15 0">
                    <joint name="seg5/left_leg/roll0" range="-0.698132 0.698132" armature="0.01" damping="0.5" axis="1 0 0"/>
                    <geom name="seg5/left_leg/link1" size="0.025 0.05" pos="0 0.0469846 -0.017101" quat="0.819152 0.573576 0 0" type="capsule"/>
                    <body name="seg5/left_leg/link2" pos="0 0.0939693 -0.034202">
                      <joint name="seg5/left_leg/roll1" range="-0.698132 0.698132" armature="0.01" damping="0.5" axis="1 0 0"/>
                      <geom name="seg5/left_leg/link2" size="0.025 0.05" pos="0 0.0383022 -0.0321394" quat="0.906308 0.422618 0 0" type="capsule"/>
                      <body name="seg5/left_leg/link3" pos="0 0.0766044 -0.0642788">
                        <joint name="seg5/left_leg/swing1" range="-0.698132 0.698132" armature="0.01" damping="0.5"/>
                        <geom name="seg5/left_leg/link3" size="0.025 0.05" pos="0 0.025 -0.0433013" quat="0.965926 0.258819 0 0" type="capsule"/>
                        <body name="seg5/left_leg/link4" pos="0 0.05 -0.0866025">
                          <joint name="seg5/left_leg/lift" range="-0.698132 0.698132" armature="0.01" damping="0.5" axis="1 0 0"/>
                          <geom name="seg5/left_leg/link4" size="0.025 0.05" pos="0 0.025 -0.0433013" quat="0.965926 0.258819 0 0" type="capsule"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
                <body name="seg5/right_leg/link0" childclass="leg" pos="0 -0.045 0">
                  <joint name="seg5/right_leg/swing" range="-0.698132 0.698132" armature="0.01" damping="0.5" axis="0 0 -1"/>
                  <geom name="seg5/right_leg/link0" size="0.025 0.075" pos="0 -0.075 0" quat="0.707107 -0.707107 0 0" type="capsule"/>
                  <body name="seg5/right_leg/link1" pos="0 -0.15 0">
                    <joint name="seg5/right_leg/roll0" range="-0.698132 0.698132" armature="0.01" damping="0.5" axis="-1 0 0"/>
                    <geom name="seg5/right_leg/link1" size="0.025 0.05" pos="0 -0.0469846 -0.017101" quat="0.819152 -0.573576 0 0" type="capsule"/>
                    <body name="seg5/right_leg/link2" pos="0 -0.0939693 -0.034202">
                      <joint name="seg5/right_leg/roll1" range="-0.698132 0.698132" armature="0.01" damping="0.5" axis="-1 0 0"/>
                      <geom name="seg5/right_leg/link2" size="0.025 0.05" pos="0 -0.0383022 -0.0321394" quat="0.906308 -0.422618 0 0" type="capsule"/>
                      <body name="seg5/right_leg/link3" pos="0 -0.0766044 -0.0642788">
                        <joint name="seg5/right_leg/swing1" range="-0.698132 0.698132" armature="0.01" damping="0.5" axis="0 0 -1"/>
                        <geom name="seg5/right_leg/link3" size="0.025 0.05" pos="0 -0.025 -0.0433013" quat="0.965926 -0.258819 0 0" type="capsule"/>
                        <body name="seg5/right_leg/link4" pos="0 -0.05 -0.0866025">
                          <joint name="seg5/right_leg/lift" range="-0.698132 0.698132" armature="0.01" damping="0.5" axis="-1 0 0"/>
                          <geom name="seg5/right_leg/link4" size="0.025 0.05" pos="0 -0.025 -0.0433013" quat="0.965926 -0.258819 0 0" type="capsule"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
          <body name="seg2/left_leg/link0" childclass="leg" pos="0 0.045 0">
            <joint name="head0/left_lift" range="-0.698132 0.698132" armature="0.01" damping="0.5" axis="1 0 0"/>
            <geom name="seg2/left_leg/link0" size="0.025 0.05" pos="0 0.025 -0.0433013" quat="0.965926 0.258819 0 0" type="capsule"/>
          </body>
          <body name="seg2/right_leg/link0" childclass="leg" pos="0 -0.045 0">
            <joint name="head0/right_lift" range="-0.698132 0.698132" armature="0.01" damping="0.5" axis="-1 0 0"/>
            <geom name="seg2/right_leg/link0" size="0.025 0.05" pos="0 -0.025 -0.0433013" quat="0.965926 -0.258819 0 0" type="capsule"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="seg1/yaw" class="segment" joint="head0/yaw0" gear="15"/>
    <general name="seg2/yaw" class="segment" joint="head0/yaw1" gear="15"/>
    <general name="seg3/yaw" class="segment" joint="body0/yaw0" gear="15"/>
    <general name="seg4/yaw" class="segment" joint="body0/yaw1" gear="15"/>
    <general name="seg5/yaw" class="segment" joint="body0/yaw2" gear="15"/>
    <general name="seg6/yaw" class="segment" joint="body1/yaw0" gear="15"/>
    <general name="seg7/yaw" class="segment" joint="body1/yaw1" gear="15"/>
    <general name="seg8/yaw" class="segment" joint="body1/yaw2" gear="15"/>
    <general name="seg8/left_leg/swing" class="leg" joint="seg8/left_leg/swing" gear="12"/>
    <general name="seg8/left_leg/roll0" class="leg" joint="seg8/left_leg/roll0" gear="12"/>
    <general name="seg8/left_leg/roll1" class="leg" joint="seg8/left_leg/roll1" gear="10"/>
    <general name="seg8/left_leg/swing1" class="leg" joint="seg8/left_leg/swing1" gear="8"/>
    <general name="seg8/left_leg/lift" class="leg" joint="seg8/left_leg/lift" gear="8"/>
    <general name="seg8/right_leg/swing" class="leg" joint="seg8/right_leg/swing" gear="12"/>
    <general name="seg8/right_leg/roll0" class="leg" joint="seg8/right_leg/roll0" gear="12"/>
    <general name="seg8/right_leg/roll1" class="leg" joint="seg8/right_leg/roll1" gear="10"/>
    <general name="seg8/right_leg/swing1" class="leg" joint="seg8/right_leg/swing1" gear="8"/>
    <general name="seg8/right_leg/lift" class="leg" joint="seg8/right_leg/lift" gear="8"/>
    <general name="seg5/left_leg/swing" class="leg" joint="seg5/left_leg/swing" gear="12"/>
    <general name="seg5/left_leg/roll0" class="leg" joint="seg5/left_leg/roll0" gear="12"/>
    <general name="seg5/left_leg/roll1" class="leg" joint="seg5/left_leg/roll1" gear="10"/>
    <general name="seg5/left_leg/swing1" class="leg" joint="seg5/left_leg/swing1" gear="8"/>
    <general name="seg5/left_leg/lift" class="leg" joint="seg5/left_leg/lift" gear="8"/>
    <general name="seg5/right_leg/swing" class="leg" joint="seg5/right_leg/swing" gear="12"/>
    <general name="seg5/right_leg/roll0" class="leg" joint="seg5/right_leg/roll0" gear="12"/>
    <general name="seg5/right_leg/roll1" class="leg" joint="seg5/right_leg/roll1" gear="10"/>
    <general name="seg5/right_leg/swing1" class="leg" joint="seg5/right_leg/swing1" gear="8"/>
    <general name="seg5/right_leg/lift" class="leg" joint="seg5/right_leg/lift" gear="8"/>
    <general name="seg2/left_leg/lift" class="leg" joint="head0/left_lift" gear="10"/>
    <general name="seg2/right_leg/lift" class="leg" joint="head0/right_lift" gear="10"/>
  </actuator>

  <keyframe>
    <key name="home"/>
  </keyframe>
</mujoco>
