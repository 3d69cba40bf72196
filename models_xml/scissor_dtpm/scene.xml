<mujoco model="scissor_dtpm scene">
  <!-- Only includes the robot and adds a light, a floor (no contacts) and a side camera. -->
  <include file="robot.xml"/>
  <worldbody>
    <light name="key" pos="0.1 -2 2.5" dir="0 0.6 -0.8"/>
    <geom name="floor" type="plane" size="2 2 0.01" pos="0 0 -0.05" rgba="0.85 0.85 0.85 1"
          contype="0" conaffinity="0"/>
    <camera name="side" pos="0.091 -3.2 0.75" xyaxes="1 0 0 0 0 1"/>
  </worldbody>
</mujoco>
