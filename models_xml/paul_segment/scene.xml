<mujoco model="paul_segment scene">
  <!-- Only includes the robot and adds a light, a floor (no contacts) and a side camera. -->
  <include file="robot.xml"/>
  <worldbody>
    <light name="key" pos="0.1 -0.6 0.9" dir="-0.1 0.6 -0.8"/>
    <geom name="floor" type="plane" size="0.5 0.5 0.01" pos="0 0 0" rgba="0.85 0.85 0.85 1"
          contype="0" conaffinity="0"/>
    <camera name="side" pos="0 -0.75 0.3" xyaxes="1 0 0 0 0 1"/>
  </worldbody>
</mujoco>
