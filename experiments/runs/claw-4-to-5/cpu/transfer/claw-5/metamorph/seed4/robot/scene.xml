<mujoco model="claw-5 scene">
  <include file="robot.xml" />
  <asset>
    <texture type="2d" colorspace="auto" name="grid" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" width="300" height="300" />
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.1" />
  </asset>
  <worldbody>
    <geom name="floor" size="0 0 0.05" type="plane" material="grid" />
    <geom name="table" size="0.3 0.3 0.1" pos="0 0 0.1" type="box" rgba="0.55 0.4 0.3 1" />
    <camera name="front" quat="0.86553 0.500857 0 0" pos="0 -0.9 0.55" />
    <light name="sun" pos="0 0 3" type="directional" />
    <body name="object" pos="0 0 0.23">
      <joint name="object/root" type="free" />
      <geom name="object/geom" size="0.03 0.03 0.03" type="box" condim="4" friction="1.5 0.01 0.001" rgba="0.2 0.8 0.3 1" mass="0.05" />
    </body>
  </worldbody>
</mujoco>
