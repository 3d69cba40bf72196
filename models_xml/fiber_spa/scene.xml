<mujoco model="fiber_spa scene">
  <!-- Only includes the robot and adds a light, a floor (no contacts) and a side camera. -->
  <!-- The module hangs tip-down from its base at the origin; the camera is the one the env renders with. -->
  <include file="robot.xml"/>
  <worldbody>
    <light name="key" pos="0.05 -0.3 0.3" dir="-0.1 1 -1"/>
    <geom name="floor" type="plane" size="0.3 0.3 0.01" pos="0 0 -0.08" rgba="0.85 0.85 0.85 1"
          contype="0" conaffinity="0"/>
    <camera name="side" pos="0.045 -0.22 0" xyaxes="1 0 0 0 0 1"/>
  </worldbody>
</mujoco>
