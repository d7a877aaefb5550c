<mujoco model="worm-10 scene">
  <include file="robot.xml" />
  <asset>
    <texture type="2d" colorspace="auto" name="grid" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" width="300" height="300" />
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.1" />
  </asset>
  <worldbody>
    <geom name="floor" size="0 0 0.05" type="plane" material="grid" />
    <camera name="track" quat="0.850651 0.525731 0 0" pos="0 -2.5 1.2" mode="trackcom" />
    <light name="sun" pos="0 0 3" type="directional" />
  </worldbody>
</mujoco>
