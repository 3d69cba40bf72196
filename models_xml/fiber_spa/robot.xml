<mujoco model="fiber_spa">
  <compiler angle="radian"/>

  <option timestep="0.0005" integrator="implicitfast">
    <flag contact="disable"/>
  </option>

  <size nkey="1"/>

  <default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" mass="0" density="0"/>
    </default>
  </default>

  <worldbody>
    <body name="base" quat="0 0 1 0">
      <geom class="visual" size="0.0066 0.0025" pos="0 0 0.0025" type="cylinder"/>
      <site name="base_sensor" size="0.002 0.002 0.002" type="box" rgba="0.2 0.2 0.9 1"/>
      <body name="seg1_start" pos="0 0 0.005">
        <inertial pos="0 0 0.00125" mass="0.00034" diaginertia="3.23708e-09 3.23708e-09 6.12e-09"/>
        <geom class="visual" size="0.006 0.00125" pos="0 0 0.00125" type="cylinder" rgba="0.9 0.6 0.2 0.8"/>
        <body name="seg1_link1" pos="0 0 0.0025">
          <inertial pos="0 0 0.0025" mass="0.00068" diaginertia="7.53667e-09 7.53667e-09 1.224e-08"/>
          <joint name="seg1_bx1" stiffness="0.01018" damping="0.0002" axis="1 0 0"/>
          <joint name="seg1_by1" stiffness="0.01018" damping="0.0002" axis="0 1 0"/>
          <geom class="visual" size="0.006 0.0025" pos="0 0 0.0025" type="cylinder" rgba="0.9 0.6 0.2 0.8"/>
          <body name="seg1_link2" pos="0 0 0.005">
            <inertial pos="0 0 0.0025" mass="0.00068" diaginertia="7.53667e-09 7.53667e-09 1.224e-08"/>
            <joint name="seg1_by2" stiffness="0.01018" damping="0.0002" axis="0 1 0"/>
            <joint name="seg1_bx2" stiffness="0.01018" damping="0.0002" axis="1 0 0"/>
            <geom class="visual" size="0.006 0.0025" pos="0 0 0.0025" type="cylinder" rgba="0.9 0.6 0.2 0.8"/>
            <body name="seg1_link3" pos="0 0 0.005">
              <inertial pos="0 0 0.0025" mass="0.00068" diaginertia="7.53667e-09 7.53667e-09 1.224e-08"/>
              <joint name="seg1_bx3" stiffness="0.01018" damping="0.0002" axis="1 0 0"/>
              <joint name="seg1_by3" stiffness="0.01018" damping="0.0002" axis="0 1 0"/>
              <geom class="visual" size="0.006 0.0025" pos="0 0 0.0025" type="cylinder" rgba="0.9 0.6 0.2 0.8"/>
              <body name="seg1_link4" pos="0 0 0.005">
                <inertial pos="0 0 0.0025" mass="0.00068" diaginertia="7.53667e-09 7.53667e-09 1.224e-08"/>
                <joint name="seg1_by4" stiffness="0.01018" damping="0.0002" axis="0 1 0"/>
                <joint name="seg1_bx4" stiffness="0.01018" damping="0.0002" axis="1 0 0"/>
                <geom class="visual" size="0.006 0.0025" pos="0 0 0.0025" type="cylinder" rgba="0.9 0.6 0.2 0.8"/>
                <body name="seg1_link5" pos="0 0 0.005">
                  <inertial pos="0 0 0.00125" mass="0.00034" diaginertia="3.23708e-09 3.23708e-09 6.12e-09"/>
                  <joint name="seg1_bx5" stiffness="0.01018" damping="0.0002" axis="1 0 0"/>
                  <joint name="seg1_by5" stiffness="0.01018" damping="0.0002" axis="0 1 0"/>
                  <geom class="visual" size="0.006 0.00125" pos="0 0 0.00125" type="cylinder" rgba="0.9 0.6 0.2 0.8"/>
                  <body name="seg1_connector" pos="0 0 0.0025">
                    <inertial pos="0 0 0.003" mass="0.001" diaginertia="1.2e-08 1.2e-08 1.8e-08"/>
                    <geom class="visual" size="0.0063 0.003" pos="0 0 0.003" type="cylinder" rgba="0.3 0.3 0.3 1"/>
                    <site name="seg1_tip" size="0.0015 0.0015 0.0015" type="box" rgba="0.9 0.1 0.1 1"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <fixed name="chamber1" springlength="0">
      <joint joint="seg1_bx1" coef="-0.0035"/>
      <joint joint="seg1_by1" coef="-2.14313e-19"/>
      <joint joint="seg1_bx2" coef="-0.0035"/>
      <joint joint="seg1_by2" coef="-2.14313e-19"/>
      <joint joint="seg1_bx3" coef="-0.0035"/>
      <joint joint="seg1_by3" coef="-2.14313e-19"/>
      <joint joint="seg1_bx4" coef="-0.0035"/>
      <joint joint="seg1_by4" coef="-2.14313e-19"/>
      <joint joint="seg1_bx5" coef="-0.0035"/>
      <joint joint="seg1_by5" coef="-2.14313e-19"/>
    </fixed>
    <fixed name="chamber2" springlength="0">
      <joint joint="seg1_bx1" coef="0.00234196"/>
      <joint joint="seg1_by1" coef="-0.00260101"/>
      <joint joint="seg1_bx2" coef="0.00234196"/>
      <joint joint="seg1_by2" coef="-0.00260101"/>
      <joint joint="seg1_bx3" coef="0.00234196"/>
      <joint joint="seg1_by3" coef="-0.00260101"/>
      <joint joint="seg1_bx4" coef="0.00234196"/>
      <joint joint="seg1_by4" coef="-0.00260101"/>
      <joint joint="seg1_bx5" coef="0.00234196"/>
      <joint joint="seg1_by5" coef="-0.00260101"/>
    </fixed>
    <fixed name="chamber3" springlength="0">
      <joint joint="seg1_bx1" coef="0.00234196"/>
      <joint joint="seg1_by1" coef="0.00260101"/>
      <joint joint="seg1_bx2" coef="0.00234196"/>
      <joint joint="seg1_by2" coef="0.00260101"/>
      <joint joint="seg1_bx3" coef="0.00234196"/>
      <joint joint="seg1_by3" coef="0.00260101"/>
      <joint joint="seg1_bx4" coef="0.00234196"/>
      <joint joint="seg1_by4" coef="0.00260101"/>
      <joint joint="seg1_bx5" coef="0.00234196"/>
      <joint joint="seg1_by5" coef="0.00260101"/>
    </fixed>
  </tendon>

  <actuator>
    <general name="p1" tendon="chamber1" ctrlrange="0 0.4" ctrllimited="true" gear="2.5"/>
    <general name="p2" tendon="chamber2" ctrlrange="0 0.4" ctrllimited="true" gear="2.5"/>
    <general name="p3" tendon="chamber3" ctrlrange="0 0.4" ctrllimited="true" gear="2.5"/>
  </actuator>

  <sensor>
    <framepos objtype="site" objname="base_sensor" reftype="site" refname="base_sensor" name="base_sensor_pos"/>
    <framequat objtype="site" objname="base_sensor" reftype="site" refname="base_sensor" name="base_sensor_quat"/>
    <framepos objtype="site" objname="seg1_tip" reftype="site" refname="base_sensor" name="seg1_tip_pos"/>
    <framequat objtype="site" objname="seg1_tip" reftype="site" refname="base_sensor" name="seg1_tip_quat"/>
  </sensor>

  <keyframe>
    <key name="home"/>
  </keyframe>
</mujoco>
