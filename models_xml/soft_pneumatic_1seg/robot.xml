<mujoco model="soft_pneumatic_1seg">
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
    <body name="base" quat="0.707107 0 0.707107 0">
      <geom class="visual" size="0.0066 0.0175" pos="0 0 0.0175" type="cylinder"/>
      <site name="base_sensor" size="0.002 0.002 0.002" type="box" rgba="0.2 0.2 0.9 1"/>
      <body name="seg1_start" pos="0 0 0.035">
        <inertial pos="0 0 0.0011" mass="0.00025" diaginertia="2.35083e-09 2.35083e-09 4.5e-09"/>
        <geom class="visual" size="0.006 0.0011" pos="0 0 0.0011" type="cylinder" rgba="0.9 0.6 0.2 0.8"/>
        <body name="seg1_link1" pos="0 0 0.0022">
          <inertial pos="0 0 0.0022" mass="0.0005" diaginertia="5.30667e-09 5.30667e-09 9e-09"/>
          <joint name="seg1_bx1" stiffness="0.0613636" damping="0.001" axis="1 0 0"/>
          <joint name="seg1_by1" stiffness="0.0613636" damping="0.001" axis="0 1 0"/>
          <geom class="visual" size="0.006 0.0022" pos="0 0 0.0022" type="cylinder" rgba="0.9 0.6 0.2 0.8"/>
          <body name="seg1_link2" pos="0 0 0.0044">
            <inertial pos="0 0 0.0022" mass="0.0005" diaginertia="5.30667e-09 5.30667e-09 9e-09"/>
            <joint name="seg1_by2" stiffness="0.0613636" damping="0.001" axis="0 1 0"/>
            <joint name="seg1_bx2" stiffness="0.0613636" damping="0.001" axis="1 0 0"/>
            <geom class="visual" size="0.006 0.0022" pos="0 0 0.0022" type="cylinder" rgba="0.9 0.6 0.2 0.8"/>
            <body name="seg1_link3" pos="0 0 0.0044">
              <inertial pos="0 0 0.0022" mass="0.0005" diaginertia="5.30667e-09 5.30667e-09 9e-09"/>
              <joint name="seg1_bx3" stiffness="0.0613636" damping="0.001" axis="1 0 0"/>
              <joint name="seg1_by3" stiffness="0.0613636" damping="0.001" axis="0 1 0"/>
              <geom class="visual" size="0.006 0.0022" pos="0 0 0.0022" type="cylinder" rgba="0.9 0.6 0.2 0.8"/>
              <body name="seg1_link4" pos="0 0 0.0044">
                <inertial pos="0 0 0.0022" mass="0.0005" diaginertia="5.30667e-09 5.30667e-09 9e-09"/>
                <joint name="seg1_by4" stiffness="0.0613636" damping="0.001" axis="0 1 0"/>
                <joint name="seg1_bx4" stiffness="0.0613636" damping="0.001" axis="1 0 0"/>
                <geom class="visual" size="0.006 0.0022" pos="0 0 0.0022" type="cylinder" rgba="0.9 0.6 0.2 0.8"/>
                <body name="seg1_link5" pos="0 0 0.0044">
                  <inertial pos="0 0 0.0011" mass="0.00025" diaginertia="2.35083e-09 2.35083e-09 4.5e-09"/>
                  <joint name="seg1_bx5" stiffness="0.0613636" damping="0.001" axis="1 0 0"/>
                  <joint name="seg1_by5" stiffness="0.0613636" damping="0.001" axis="0 1 0"/>
                  <geom class="visual" size="0.006 0.0011" pos="0 0 0.0011" type="cylinder" rgba="0.9 0.6 0.2 0.8"/>
                  <body name="seg1_connector" pos="0 0 0.0022">
                    <inertial pos="0 0 0.0015" mass="0.001" diaginertia="9.75e-09 9.75e-09 1.8e-08"/>
                    <geom class="visual" size="0.0063 0.0015" pos="0 0 0.0015" type="cylinder" rgba="0.3 0.3 0.3 1"/>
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
      <joint joint="seg1_by1" coef="-0.0035"/>
      <joint joint="seg1_by2" coef="-0.0035"/>
      <joint joint="seg1_by3" coef="-0.0035"/>
      <joint joint="seg1_by4" coef="-0.0035"/>
      <joint joint="seg1_by5" coef="-0.0035"/>
    </fixed>
    <fixed name="chamber2" springlength="0">
      <joint joint="seg1_bx1" coef="0.00303109"/>
      <joint joint="seg1_by1" coef="0.00175"/>
      <joint joint="seg1_bx2" coef="0.00303109"/>
      <joint joint="seg1_by2" coef="0.00175"/>
      <joint joint="seg1_bx3" coef="0.00303109"/>
      <joint joint="seg1_by3" coef="0.00175"/>
      <joint joint="seg1_bx4" coef="0.00303109"/>
      <joint joint="seg1_by4" coef="0.00175"/>
      <joint joint="seg1_bx5" coef="0.00303109"/>
      <joint joint="seg1_by5" coef="0.00175"/>
    </fixed>
    <fixed name="chamber3" springlength="0">
      <joint joint="seg1_bx1" coef="-0.00303109"/>
      <joint joint="seg1_by1" coef="0.00175"/>
      <joint joint="seg1_bx2" coef="-0.00303109"/>
      <joint joint="seg1_by2" coef="0.00175"/>
      <joint joint="seg1_bx3" coef="-0.00303109"/>
      <joint joint="seg1_by3" coef="0.00175"/>
      <joint joint="seg1_bx4" coef="-0.00303109"/>
      <joint joint="seg1_by4" coef="0.00175"/>
      <joint joint="seg1_bx5" coef="-0.00303109"/>
      <joint joint="seg1_by5" coef="0.00175"/>
    </fixed>
  </tendon>

  <actuator>
    <general name="p1" tendon="chamber1" ctrlrange="0 1.8" ctrllimited="true" gear="0.8"/>
    <general name="p2" tendon="chamber2" ctrlrange="0 1.8" ctrllimited="true" gear="0.8"/>
    <general name="p3" tendon="chamber3" ctrlrange="0 1.8" ctrllimited="true" gear="0.8"/>
  </actuator>

  <sensor>
    <framepos objtype="site" objname="base_sensor" reftype="site" refname="base_sensor" name="base_sensor_pos"/>
    <framequat objtype="site" objname="base_sensor" reftype="site" refname="base_sensor" name="base_sensor_quat"/>
    <framepos objtype="site" objname="seg1_tip" reftype="site" refname="base_sensor" name="seg1_tip_pos"/>
    <framequat objtype="site" objname="seg1_tip" reftype="site" refname="base_sensor" name="seg1_tip_quat"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0 0.00696562 0.00485543 0 0 0.00309702 0.00169035 0 0 0.000635376"/>
  </keyframe>
</mujoco>
