<mujoco model="paul_segment">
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
    <body name="base" pos="0 0 0.45" quat="0 1 0 0">
      <geom class="visual" size="0.03575 0.005" pos="0 0 -0.005" type="cylinder" rgba="0.4 0.4 0.4 1"/>
      <site name="base_frame" size="0.003 0.003 0.003" type="box" rgba="0.2 0.2 0.9 1"/>
      <body name="seg_start">
        <inertial pos="0 0 0.00416667" mass="0.0125" diaginertia="2.43562e-06 2.43562e-06 4.72656e-06"/>
        <geom class="visual" size="0.0275 0.00416667" pos="0 0 0.00416667" type="cylinder" rgba="0.85 0.85 0.8 0.9"/>
        <site name="s1a0" size="0.0015" pos="0.0272324 0.00382726 0" group="3" rgba="0.1 0.1 0.1 1"/>
        <site name="s1b0" size="0.0015" pos="0.0272324 -0.00382726 0" group="3" rgba="0.1 0.1 0.1 1"/>
        <site name="s2a0" size="0.0015" pos="-0.0169307 0.0216703 0" group="3" rgba="0.1 0.1 0.1 1"/>
        <site name="s2b0" size="0.0015" pos="-0.0103017 0.0254976 0" group="3" rgba="0.1 0.1 0.1 1"/>
        <site name="s3a0" size="0.0015" pos="-0.0103017 -0.0254976 0" group="3" rgba="0.1 0.1 0.1 1"/>
        <site name="s3b0" size="0.0015" pos="-0.0169307 -0.0216703 0" group="3" rgba="0.1 0.1 0.1 1"/>
        <body name="seg_link1" pos="0 0 0.00833333">
          <inertial pos="0 0 0.00833333" mass="0.025" diaginertia="5.30527e-06 5.30527e-06 9.45312e-06"/>
          <joint name="seg_ax1" type="slide" stiffness="60000" damping="15"/>
          <joint name="seg_bx1" stiffness="3.6" damping="0.12" axis="1 0 0"/>
          <joint name="seg_by1" stiffness="3.6" damping="0.12" axis="0 1 0"/>
          <geom class="visual" size="0.0275 0.00833333" pos="0 0 0.00833333" type="cylinder" rgba="0.85 0.85 0.8 0.9"/>
          <site name="s1a1" size="0.0015" pos="0.0272324 0.00382726 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
          <site name="s1b1" size="0.0015" pos="0.0272324 -0.00382726 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
          <site name="s2a1" size="0.0015" pos="-0.0169307 0.0216703 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
          <site name="s2b1" size="0.0015" pos="-0.0103017 0.0254976 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
          <site name="s3a1" size="0.0015" pos="-0.0103017 -0.0254976 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
          <site name="s3b1" size="0.0015" pos="-0.0169307 -0.0216703 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
          <body name="seg_link2" pos="0 0 0.0166667">
            <inertial pos="0 0 0.00833333" mass="0.025" diaginertia="5.30527e-06 5.30527e-06 9.45312e-06"/>
            <joint name="seg_ax2" type="slide" stiffness="60000" damping="15"/>
            <joint name="seg_by2" stiffness="3.6" damping="0.12" axis="0 1 0"/>
            <joint name="seg_bx2" stiffness="3.6" damping="0.12" axis="1 0 0"/>
            <geom class="visual" size="0.0275 0.00833333" pos="0 0 0.00833333" type="cylinder" rgba="0.85 0.85 0.8 0.9"/>
            <site name="s1a2" size="0.0015" pos="0.0272324 0.00382726 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
            <site name="s1b2" size="0.0015" pos="0.0272324 -0.00382726 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
            <site name="s2a2" size="0.0015" pos="-0.0169307 0.0216703 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
            <site name="s2b2" size="0.0015" pos="-0.0103017 0.0254976 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
            <site name="s3a2" size="0.0015" pos="-0.0103017 -0.0254976 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
            <site name="s3b2" size="0.0015" pos="-0.0169307 -0.0216703 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
            <body name="seg_link3" pos="0 0 0.0166667">
              <inertial pos="0 0 0.00833333" mass="0.025" diaginertia="5.30527e-06 5.30527e-06 9.45312e-06"/>
              <joint name="seg_ax3" type="slide" stiffness="60000" damping="15"/>
              <joint name="seg_bx3" stiffness="3.6" damping="0.12" axis="1 0 0"/>
              <joint name="seg_by3" stiffness="3.6" damping="0.12" axis="0 1 0"/>
              <geom class="visual" size="0.0275 0.00833333" pos="0 0 0.00833333" type="cylinder" rgba="0.85 0.85 0.8 0.9"/>
              <site name="s1a3" size="0.0015" pos="0.0272324 0.00382726 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
              <site name="s1b3" size="0.0015" pos="0.0272324 -0.00382726 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
              <site name="s2a3" size="0.0015" pos="-0.0169307 0.0216703 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
              <site name="s2b3" size="0.0015" pos="-0.0103017 0.0254976 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
              <site name="s3a3" size="0.0015" pos="-0.0103017 -0.0254976 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
              <site name="s3b3" size="0.0015" pos="-0.0169307 -0.0216703 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
              <body name="seg_link4" pos="0 0 0.0166667">
                <inertial pos="0 0 0.00833333" mass="0.025" diaginertia="5.30527e-06 5.30527e-06 9.45312e-06"/>
                <joint name="seg_ax4" type="slide" stiffness="60000" damping="15"/>
                <joint name="seg_by4" stiffness="3.6" damping="0.12" axis="0 1 0"/>
                <joint name="seg_bx4" stiffness="3.6" damping="0.12" axis="1 0 0"/>
                <geom class="visual" size="0.0275 0.00833333" pos="0 0 0.00833333" type="cylinder" rgba="0.85 0.85 0.8 0.9"/>
                <site name="s1a4" size="0.0015" pos="0.0272324 0.00382726 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
                <site name="s1b4" size="0.0015" pos="0.0272324 -0.00382726 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
                <site name="s2a4" size="0.0015" pos="-0.0169307 0.0216703 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
                <site name="s2b4" size="0.0015" pos="-0.0103017 0.0254976 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
                <site name="s3a4" size="0.0015" pos="-0.0103017 -0.0254976 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
                <site name="s3b4" size="0.0015" pos="-0.0169307 -0.0216703 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
                <body name="seg_link5" pos="0 0 0.0166667">
                  <inertial pos="0 0 0.00833333" mass="0.025" diaginertia="5.30527e-06 5.30527e-06 9.45312e-06"/>
                  <joint name="seg_ax5" type="slide" stiffness="60000" damping="15"/>
                  <joint name="seg_bx5" stiffness="3.6" damping="0.12" axis="1 0 0"/>
                  <joint name="seg_by5" stiffness="3.6" damping="0.12" axis="0 1 0"/>
                  <geom class="visual" size="0.0275 0.00833333" pos="0 0 0.00833333" type="cylinder" rgba="0.85 0.85 0.8 0.9"/>
                  <site name="s1a5" size="0.0015" pos="0.0272324 0.00382726 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
                  <site name="s1b5" size="0.0015" pos="0.0272324 -0.00382726 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
                  <site name="s2a5" size="0.0015" pos="-0.0169307 0.0216703 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
                  <site name="s2b5" size="0.0015" pos="-0.0103017 0.0254976 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
                  <site name="s3a5" size="0.0015" pos="-0.0103017 -0.0254976 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
                  <site name="s3b5" size="0.0015" pos="-0.0169307 -0.0216703 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
                  <body name="seg_link6" pos="0 0 0.0166667">
                    <inertial pos="0 0 0.00416667" mass="0.0125" diaginertia="2.43562e-06 2.43562e-06 4.72656e-06"/>
                    <joint name="seg_ax6" type="slide" stiffness="60000" damping="15"/>
                    <joint name="seg_by6" stiffness="3.6" damping="0.12" axis="0 1 0"/>
                    <joint name="seg_bx6" stiffness="3.6" damping="0.12" axis="1 0 0"/>
                    <geom class="visual" size="0.0275 0.00416667" pos="0 0 0.00416667" type="cylinder" rgba="0.85 0.85 0.8 0.9"/>
                    <site name="s1a6" size="0.0015" pos="0.0272324 0.00382726 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
                    <site name="s1b6" size="0.0015" pos="0.0272324 -0.00382726 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
                    <site name="s2a6" size="0.0015" pos="-0.0169307 0.0216703 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
                    <site name="s2b6" size="0.0015" pos="-0.0103017 0.0254976 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
                    <site name="s3a6" size="0.0015" pos="-0.0103017 -0.0254976 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
                    <site name="s3b6" size="0.0015" pos="-0.0169307 -0.0216703 0.00833333" group="3" rgba="0.1 0.1 0.1 1"/>
                    <body name="seg_connector" pos="0 0 0.00833333">
                      <inertial pos="0 0 0.0125" mass="0.037" diaginertia="8.9224e-06 8.9224e-06 1.39906e-05"/>
                      <geom class="visual" size="0.028875 0.0125" pos="0 0 0.0125" type="cylinder" rgba="0.3 0.3 0.3 1"/>
                      <site name="tip" size="0.004 0.004 0.004" type="box" rgba="0.1 0.8 0.1 1"/>
                    </body>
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
    <fixed name="bladder1" springlength="0">
      <joint joint="seg_by1" coef="-0.014"/>
      <joint joint="seg_ax1" coef="1"/>
      <joint joint="seg_by2" coef="-0.014"/>
      <joint joint="seg_ax2" coef="1"/>
      <joint joint="seg_by3" coef="-0.014"/>
      <joint joint="seg_ax3" coef="1"/>
      <joint joint="seg_by4" coef="-0.014"/>
      <joint joint="seg_ax4" coef="1"/>
      <joint joint="seg_by5" coef="-0.014"/>
      <joint joint="seg_ax5" coef="1"/>
      <joint joint="seg_by6" coef="-0.014"/>
      <joint joint="seg_ax6" coef="1"/>
    </fixed>
    <fixed name="bladder2" springlength="0">
      <joint joint="seg_bx1" coef="0.0121244"/>
      <joint joint="seg_by1" coef="0.007"/>
      <joint joint="seg_ax1" coef="1"/>
      <joint joint="seg_bx2" coef="0.0121244"/>
      <joint joint="seg_by2" coef="0.007"/>
      <joint joint="seg_ax2" coef="1"/>
      <joint joint="seg_bx3" coef="0.0121244"/>
      <joint joint="seg_by3" coef="0.007"/>
      <joint joint="seg_ax3" coef="1"/>
      <joint joint="seg_bx4" coef="0.0121244"/>
      <joint joint="seg_by4" coef="0.007"/>
      <joint joint="seg_ax4" coef="1"/>
      <joint joint="seg_bx5" coef="0.0121244"/>
      <joint joint="seg_by5" coef="0.007"/>
      <joint joint="seg_ax5" coef="1"/>
      <joint joint="seg_bx6" coef="0.0121244"/>
      <joint joint="seg_by6" coef="0.007"/>
      <joint joint="seg_ax6" coef="1"/>
    </fixed>
    <fixed name="bladder3" springlength="0">
      <joint joint="seg_bx1" coef="-0.0121244"/>
      <joint joint="seg_by1" coef="0.007"/>
      <joint joint="seg_ax1" coef="1"/>
      <joint joint="seg_bx2" coef="-0.0121244"/>
      <joint joint="seg_by2" coef="0.007"/>
      <joint joint="seg_ax2" coef="1"/>
      <joint joint="seg_bx3" coef="-0.0121244"/>
      <joint joint="seg_by3" coef="0.007"/>
      <joint joint="seg_ax3" coef="1"/>
      <joint joint="seg_bx4" coef="-0.0121244"/>
      <joint joint="seg_by4" coef="0.007"/>
      <joint joint="seg_ax4" coef="1"/>
      <joint joint="seg_bx5" coef="-0.0121244"/>
      <joint joint="seg_by5" coef="0.007"/>
      <joint joint="seg_ax5" coef="1"/>
      <joint joint="seg_bx6" coef="-0.0121244"/>
      <joint joint="seg_by6" coef="0.007"/>
      <joint joint="seg_ax6" coef="1"/>
    </fixed>
    <spatial name="sensor1" width="0.001" rgba="0.05 0.05 0.05 1" springlength="0.207655">
      <site site="s1a0"/>
      <site site="s1a1"/>
      <site site="s1a2"/>
      <site site="s1a3"/>
      <site site="s1a4"/>
      <site site="s1a5"/>
      <site site="s1a6"/>
      <site site="s1b6"/>
      <site site="s1b5"/>
      <site site="s1b4"/>
      <site site="s1b3"/>
      <site site="s1b2"/>
      <site site="s1b1"/>
      <site site="s1b0"/>
    </spatial>
    <spatial name="sensor2" width="0.001" rgba="0.05 0.05 0.05 1" springlength="0.207655">
      <site site="s2a0"/>
      <site site="s2a1"/>
      <site site="s2a2"/>
      <site site="s2a3"/>
      <site site="s2a4"/>
      <site site="s2a5"/>
      <site site="s2a6"/>
      <site site="s2b6"/>
      <site site="s2b5"/>
      <site site="s2b4"/>
      <site site="s2b3"/>
      <site site="s2b2"/>
      <site site="s2b1"/>
      <site site="s2b0"/>
    </spatial>
    <spatial name="sensor3" width="0.001" rgba="0.05 0.05 0.05 1" springlength="0.207655">
      <site site="s3a0"/>
      <site site="s3a1"/>
      <site site="s3a2"/>
      <site site="s3a3"/>
      <site site="s3a4"/>
      <site site="s3a5"/>
      <site site="s3a6"/>
      <site site="s3b6"/>
      <site site="s3b5"/>
      <site site="s3b4"/>
      <site site="s3b3"/>
      <site site="s3b2"/>
      <site site="s3b1"/>
      <site site="s3b0"/>
    </spatial>
  </tendon>

  <actuator>
    <general name="p1" tendon="bladder1" ctrlrange="0 1.5" ctrllimited="true" gear="40"/>
    <general name="p2" tendon="bladder2" ctrlrange="0 1.5" ctrllimited="true" gear="40"/>
    <general name="p3" tendon="bladder3" ctrlrange="0 1.5" ctrllimited="true" gear="40"/>
  </actuator>

  <sensor>
    <framepos objtype="site" objname="tip" reftype="site" refname="base_frame" name="tip_pos"/>

    <tendonpos tendon="sensor1" name="sensor1_length"/>

    <tendonpos tendon="sensor2" name="sensor2_length"/>

    <tendonpos tendon="sensor3" name="sensor3_length"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="2.85308e-05 0 0 2.44433e-05 0 0 2.03557e-05 0 0 1.62683e-05 0 0 1.21808e-05 0 0 8.09325e-06 0 0"/>
  </keyframe>
</mujoco>
