<mujoco model="trunk_arm">
  <compiler angle="radian"/>

  <option timestep="0.001" integrator="implicitfast">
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
      <geom class="visual" size="0.0196 0.005" pos="0 0 -0.005" type="cylinder" rgba="0.4 0.4 0.4 1"/>
      <site name="base_sensor" size="0.004 0.004 0.004" type="box" rgba="0.2 0.2 0.9 1"/>
      <body name="seg1_start">
        <inertial pos="0 0 0.006875" mass="0.00640074" diaginertia="4.14481e-07 4.14481e-07 6.27273e-07"/>
        <geom class="visual" size="0.014 0.006875" pos="0 0 0.006875" type="cylinder" rgba="0.85 0.8 0.7 0.9"/>
        <site name="seg1_strip1_a" size="0.0015" pos="0.014 0 0" group="3" rgba="0.1 0.7 0.2 1"/>
        <site name="seg1_strip2_a" size="0.0015" pos="0 0.014 0" group="3" rgba="0.1 0.7 0.2 1"/>
        <site name="seg1_strip3_a" size="0.0015" pos="-0.014 0 0" group="3" rgba="0.1 0.7 0.2 1"/>
        <site name="seg1_strip4_a" size="0.0015" pos="0 -0.014 0" group="3" rgba="0.1 0.7 0.2 1"/>
        <site name="seg1_strip1_m0" size="0.0015" pos="0.014 0 0.006875" group="3" rgba="0.1 0.7 0.2 1"/>
        <site name="seg1_strip2_m0" size="0.0015" pos="0 0.014 0.006875" group="3" rgba="0.1 0.7 0.2 1"/>
        <site name="seg1_strip3_m0" size="0.0015" pos="-0.014 0 0.006875" group="3" rgba="0.1 0.7 0.2 1"/>
        <site name="seg1_strip4_m0" size="0.0015" pos="0 -0.014 0.006875" group="3" rgba="0.1 0.7 0.2 1"/>
        <body name="seg1_link1" pos="0 0 0.01375">
          <inertial pos="0 0 0.01375" mass="0.0128015" diaginertia="1.43403e-06 1.43403e-06 1.25455e-06"/>
          <joint name="seg1_ext1" type="slide" stiffness="9122.91" damping="2463.19"/>
          <joint name="seg1_bx1" stiffness="0.228876" damping="0.0617964" axis="1 0 0"/>
          <joint name="seg1_by1" stiffness="0.228876" damping="0.0617964" axis="0 1 0"/>
          <geom class="visual" size="0.014 0.01375" pos="0 0 0.01375" type="cylinder" rgba="0.85 0.8 0.7 0.9"/>
          <site name="seg1_strip1_m1" size="0.0015" pos="0.014 0 0.01375" group="3" rgba="0.1 0.7 0.2 1"/>
          <site name="seg1_strip2_m1" size="0.0015" pos="0 0.014 0.01375" group="3" rgba="0.1 0.7 0.2 1"/>
          <site name="seg1_strip3_m1" size="0.0015" pos="-0.014 0 0.01375" group="3" rgba="0.1 0.7 0.2 1"/>
          <site name="seg1_strip4_m1" size="0.0015" pos="0 -0.014 0.01375" group="3" rgba="0.1 0.7 0.2 1"/>
          <body name="seg1_link2" pos="0 0 0.0275">
            <inertial pos="0 0 0.01375" mass="0.0128015" diaginertia="1.43403e-06 1.43403e-06 1.25455e-06"/>
            <joint name="seg1_ext2" type="slide" stiffness="9122.91" damping="2463.19"/>
            <joint name="seg1_by2" stiffness="0.228876" damping="0.0617964" axis="0 1 0"/>
            <joint name="seg1_bx2" stiffness="0.228876" damping="0.0617964" axis="1 0 0"/>
            <geom class="visual" size="0.014 0.01375" pos="0 0 0.01375" type="cylinder" rgba="0.85 0.8 0.7 0.9"/>
            <site name="seg1_strip1_m2" size="0.0015" pos="0.014 0 0.01375" group="3" rgba="0.1 0.7 0.2 1"/>
            <site name="seg1_strip2_m2" size="0.0015" pos="0 0.014 0.01375" group="3" rgba="0.1 0.7 0.2 1"/>
            <site name="seg1_strip3_m2" size="0.0015" pos="-0.014 0 0.01375" group="3" rgba="0.1 0.7 0.2 1"/>
            <site name="seg1_strip4_m2" size="0.0015" pos="0 -0.014 0.01375" group="3" rgba="0.1 0.7 0.2 1"/>
            <body name="seg1_link3" pos="0 0 0.0275">
              <inertial pos="0 0 0.01375" mass="0.0128015" diaginertia="1.43403e-06 1.43403e-06 1.25455e-06"/>
              <joint name="seg1_ext3" type="slide" stiffness="9122.91" damping="2463.19"/>
              <joint name="seg1_bx3" stiffness="0.228876" damping="0.0617964" axis="1 0 0"/>
              <joint name="seg1_by3" stiffness="0.228876" damping="0.0617964" axis="0 1 0"/>
              <geom class="visual" size="0.014 0.01375" pos="0 0 0.01375" type="cylinder" rgba="0.85 0.8 0.7 0.9"/>
              <site name="seg1_strip1_m3" size="0.0015" pos="0.014 0 0.01375" group="3" rgba="0.1 0.7 0.2 1"/>
              <site name="seg1_strip2_m3" size="0.0015" pos="0 0.014 0.01375" group="3" rgba="0.1 0.7 0.2 1"/>
              <site name="seg1_strip3_m3" size="0.0015" pos="-0.014 0 0.01375" group="3" rgba="0.1 0.7 0.2 1"/>
              <site name="seg1_strip4_m3" size="0.0015" pos="0 -0.014 0.01375" group="3" rgba="0.1 0.7 0.2 1"/>
              <body name="seg1_link4" pos="0 0 0.0275">
                <inertial pos="0 0 0.006875" mass="0.00640074" diaginertia="4.14481e-07 4.14481e-07 6.27273e-07"/>
                <joint name="seg1_ext4" type="slide" stiffness="9122.91" damping="2463.19"/>
                <joint name="seg1_by4" stiffness="0.228876" damping="0.0617964" axis="0 1 0"/>
                <joint name="seg1_bx4" stiffness="0.228876" damping="0.0617964" axis="1 0 0"/>
                <geom class="visual" size="0.014 0.006875" pos="0 0 0.006875" type="cylinder" rgba="0.85 0.8 0.7 0.9"/>
                <site name="seg1_strip1_m4" size="0.0015" pos="0.014 0 0.006875" group="3" rgba="0.1 0.7 0.2 1"/>
                <site name="seg1_strip2_m4" size="0.0015" pos="0 0.014 0.006875" group="3" rgba="0.1 0.7 0.2 1"/>
                <site name="seg1_strip3_m4" size="0.0015" pos="-0.014 0 0.006875" group="3" rgba="0.1 0.7 0.2 1"/>
                <site name="seg1_strip4_m4" size="0.0015" pos="0 -0.014 0.006875" group="3" rgba="0.1 0.7 0.2 1"/>
                <body name="seg1_connector" pos="0 0 0.01375">
                  <inertial pos="0 0 0" mass="0.01" diaginertia="5.43333e-07 5.43333e-07 9.8e-07"/>
                  <geom class="visual" size="0.0154 0.004" type="cylinder" rgba="0.3 0.3 0.3 1"/>
                  <site name="seg1_tip" size="0.003 0.003 0.003" type="box" rgba="0.9 0.1 0.1 1"/>
                  <site name="seg1_strip1_b" size="0.0015" pos="0.014 0 0" group="3" rgba="0.1 0.7 0.2 1"/>
                  <site name="seg1_strip2_b" size="0.0015" pos="0 0.014 0" group="3" rgba="0.1 0.7 0.2 1"/>
                  <site name="seg1_strip3_b" size="0.0015" pos="-0.014 0 0" group="3" rgba="0.1 0.7 0.2 1"/>
                  <site name="seg1_strip4_b" size="0.0015" pos="0 -0.014 0" group="3" rgba="0.1 0.7 0.2 1"/>
                  <body name="seg2_start">
                    <inertial pos="0 0 0.00625" mass="0.00463876" diaginertia="2.41602e-07 2.41602e-07 3.62403e-07"/>
                    <geom class="visual" size="0.0125 0.00625" pos="0 0 0.00625" type="cylinder" rgba="0.85 0.8 0.7 0.9"/>
                    <site name="seg2_strip1_a" size="0.0015" pos="0.0125 0 0" group="3" rgba="0.1 0.7 0.2 1"/>
                    <site name="seg2_strip2_a" size="0.0015" pos="0 0.0125 0" group="3" rgba="0.1 0.7 0.2 1"/>
                    <site name="seg2_strip3_a" size="0.0015" pos="-0.0125 0 0" group="3" rgba="0.1 0.7 0.2 1"/>
                    <site name="seg2_strip4_a" size="0.0015" pos="0 -0.0125 0" group="3" rgba="0.1 0.7 0.2 1"/>
                    <site name="seg2_strip1_m0" size="0.0015" pos="0.0125 0 0.00625" group="3" rgba="0.1 0.7 0.2 1"/>
                    <site name="seg2_strip2_m0" size="0.0015" pos="0 0.0125 0.00625" group="3" rgba="0.1 0.7 0.2 1"/>
                    <site name="seg2_strip3_m0" size="0.0015" pos="-0.0125 0 0.00625" group="3" rgba="0.1 0.7 0.2 1"/>
                    <site name="seg2_strip4_m0" size="0.0015" pos="0 -0.0125 0.00625" group="3" rgba="0.1 0.7 0.2 1"/>
                    <body name="seg2_link1" pos="0 0 0.0125">
                      <inertial pos="0 0 0.0125" mass="0.00927752" diaginertia="8.45607e-07 8.45607e-07 7.24806e-07"/>
                      <joint name="seg2_ext1" type="slide" stiffness="8000" damping="2160"/>
                      <joint name="seg2_bx1" stiffness="0.16" damping="0.0432" axis="1 0 0"/>
                      <joint name="seg2_by1" stiffness="0.16" damping="0.0432" axis="0 1 0"/>
                      <geom class="visual" size="0.0125 0.0125" pos="0 0 0.0125" type="cylinder" rgba="0.85 0.8 0.7 0.9"/>
                      <site name="seg2_strip1_m1" size="0.0015" pos="0.0125 0 0.0125" group="3" rgba="0.1 0.7 0.2 1"/>
                      <site name="seg2_strip2_m1" size="0.0015" pos="0 0.0125 0.0125" group="3" rgba="0.1 0.7 0.2 1"/>
                      <site name="seg2_strip3_m1" size="0.0015" pos="-0.0125 0 0.0125" group="3" rgba="0.1 0.7 0.2 1"/>
                      <site name="seg2_strip4_m1" size="0.0015" pos="0 -0.0125 0.0125" group="3" rgba="0.1 0.7 0.2 1"/>
                      <body name="seg2_link2" pos="0 0 0.025">
                        <inertial pos="0 0 0.0125" mass="0.00927752" diaginertia="8.45607e-07 8.45607e-07 7.24806e-07"/>
                        <joint name="seg2_ext2" type="slide" stiffness="8000" damping="2160"/>
                        <joint name="seg2_by2" stiffness="0.16" damping="0.0432" axis="0 1 0"/>
                        <joint name="seg2_bx2" stiffness="0.16" damping="0.0432" axis="1 0 0"/>
                        <geom class="visual" size="0.0125 0.0125" pos="0 0 0.0125" type="cylinder" rgba="0.85 0.8 0.7 0.9"/>
                        <site name="seg2_strip1_m2" size="0.0015" pos="0.0125 0 0.0125" group="3" rgba="0.1 0.7 0.2 1"/>
                        <site name="seg2_strip2_m2" size="0.0015" pos="0 0.0125 0.0125" group="3" rgba="0.1 0.7 0.2 1"/>
                        <site name="seg2_strip3_m2" size="0.0015" pos="-0.0125 0 0.0125" group="3" rgba="0.1 0.7 0.2 1"/>
                        <site name="seg2_strip4_m2" size="0.0015" pos="0 -0.0125 0.0125" group="3" rgba="0.1 0.7 0.2 1"/>
                        <body name="seg2_link3" pos="0 0 0.025">
                          <inertial pos="0 0 0.0125" mass="0.00927752" diaginertia="8.45607e-07 8.45607e-07 7.24806e-07"/>
                          <joint name="seg2_ext3" type="slide" stiffness="8000" damping="2160"/>
                          <joint name="seg2_bx3" stiffness="0.16" damping="0.0432" axis="1 0 0"/>
                          <joint name="seg2_by3" stiffness="0.16" damping="0.0432" axis="0 1 0"/>
                          <geom class="visual" size="0.0125 0.0125" pos="0 0 0.0125" type="cylinder" rgba="0.85 0.8 0.7 0.9"/>
                          <site name="seg2_strip1_m3" size="0.0015" pos="0.0125 0 0.0125" group="3" rgba="0.1 0.7 0.2 1"/>
                          <site name="seg2_strip2_m3" size="0.0015" pos="0 0.0125 0.0125" group="3" rgba="0.1 0.7 0.2 1"/>
                          <site name="seg2_strip3_m3" size="0.0015" pos="-0.0125 0 0.0125" group="3" rgba="0.1 0.7 0.2 1"/>
                          <site name="seg2_strip4_m3" size="0.0015" pos="0 -0.0125 0.0125" group="3" rgba="0.1 0.7 0.2 1"/>
                          <body name="seg2_link4" pos="0 0 0.025">
                            <inertial pos="0 0 0.00625" mass="0.00463876" diaginertia="2.41602e-07 2.41602e-07 3.62403e-07"/>
                            <joint name="seg2_ext4" type="slide" stiffness="8000" damping="2160"/>
                            <joint name="seg2_by4" stiffness="0.16" damping="0.0432" axis="0 1 0"/>
                            <joint name="seg2_bx4" stiffness="0.16" damping="0.0432" axis="1 0 0"/>
                            <geom class="visual" size="0.0125 0.00625" pos="0 0 0.00625" type="cylinder" rgba="0.85 0.8 0.7 0.9"/>
                            <site name="seg2_strip1_m4" size="0.0015" pos="0.0125 0 0.00625" group="3" rgba="0.1 0.7 0.2 1"/>
                            <site name="seg2_strip2_m4" size="0.0015" pos="0 0.0125 0.00625" group="3" rgba="0.1 0.7 0.2 1"/>
                            <site name="seg2_strip3_m4" size="0.0015" pos="-0.0125 0 0.00625" group="3" rgba="0.1 0.7 0.2 1"/>
                            <site name="seg2_strip4_m4" size="0.0015" pos="0 -0.0125 0.00625" group="3" rgba="0.1 0.7 0.2 1"/>
                            <body name="seg2_connector" pos="0 0 0.0125">
                              <inertial pos="0 0 0" mass="0.01" diaginertia="4.43958e-07 4.43958e-07 7.8125e-07"/>
                              <geom class="visual" size="0.01375 0.004" type="cylinder" rgba="0.3 0.3 0.3 1"/>
                              <site name="seg2_tip" size="0.003 0.003 0.003" type="box" rgba="0.9 0.1 0.1 1"/>
                              <site name="seg2_strip1_b" size="0.0015" pos="0.0125 0 0" group="3" rgba="0.1 0.7 0.2 1"/>
                              <site name="seg2_strip2_b" size="0.0015" pos="0 0.0125 0" group="3" rgba="0.1 0.7 0.2 1"/>
                              <site name="seg2_strip3_b" size="0.0015" pos="-0.0125 0 0" group="3" rgba="0.1 0.7 0.2 1"/>
                              <site name="seg2_strip4_b" size="0.0015" pos="0 -0.0125 0" group="3" rgba="0.1 0.7 0.2 1"/>
                              <body name="seg3_start">
                                <inertial pos="0 0 0.005625" mass="0.00323303" diaginertia="1.31897e-07 1.31897e-07 1.95598e-07"/>
                                <geom class="visual" size="0.011 0.005625" pos="0 0 0.005625" type="cylinder" rgba="0.85 0.8 0.7 0.9"/>
                                <site name="seg3_strip1_a" size="0.0015" pos="0.011 0 0" group="3" rgba="0.1 0.7 0.2 1"/>
                                <site name="seg3_strip2_a" size="0.0015" pos="0 0.011 0" group="3" rgba="0.1 0.7 0.2 1"/>
                                <site name="seg3_strip3_a" size="0.0015" pos="-0.011 0 0" group="3" rgba="0.1 0.7 0.2 1"/>
                                <site name="seg3_strip4_a" size="0.0015" pos="0 -0.011 0" group="3" rgba="0.1 0.7 0.2 1"/>
                                <site name="seg3_strip1_m0" size="0.0015" pos="0.011 0 0.005625" group="3" rgba="0.1 0.7 0.2 1"/>
                                <site name="seg3_strip2_m0" size="0.0015" pos="0 0.011 0.005625" group="3" rgba="0.1 0.7 0.2 1"/>
                                <site name="seg3_strip3_m0" size="0.0015" pos="-0.011 0 0.005625" group="3" rgba="0.1 0.7 0.2 1"/>
                                <site name="seg3_strip4_m0" size="0.0015" pos="0 -0.011 0.005625" group="3" rgba="0.1 0.7 0.2 1"/>
                                <body name="seg3_link1" pos="0 0 0.01125">
                                  <inertial pos="0 0 0.01125" mass="0.00646606" diaginertia="4.68385e-07 4.68385e-07 3.91196e-07"/>
                                  <joint name="seg3_ext1" type="slide" stiffness="6883.56" damping="1858.56"/>
                                  <joint name="seg3_bx1" stiffness="0.106613" damping="0.0287854" axis="1 0 0"/>
                                  <joint name="seg3_by1" stiffness="0.106613" damping="0.0287854" axis="0 1 0"/>
                                  <geom class="visual" size="0.011 0.01125" pos="0 0 0.01125" type="cylinder" rgba="0.85 0.8 0.7 0.9"/>
                                  <site name="seg3_strip1_m1" size="0.0015" pos="0.011 0 0.01125" group="3" rgba="0.1 0.7 0.2 1"/>
                                  <site name="seg3_strip2_m1" size="0.0015" pos="0 0.011 0.01125" group="3" rgba="0.1 0.7 0.2 1"/>
                                  <site name="seg3_strip3_m1" size="0.0015" pos="-0.011 0 0.01125" group="3" rgba="0.1 0.7 0.2 1"/>
                                  <site name="seg3_strip4_m1" size="0.0015" pos="0 -0.011 0.01125" group="3" rgba="0.1 0.7 0.2 1"/>
                                  <body name="seg3_link2" pos="0 0 0.0225">
                                    <inertial pos="0 0 0.01125" mass="0.00646606" diaginertia="4.68385e-07 4.68385e-07 3.91196e-07"/>
                                    <joint name="seg3_ext2" type="slide" stiffness="6883.56" damping="1858.56"/>
                                    <joint name="seg3_by2" stiffness="0.106613" damping="0.0287854" axis="0 1 0"/>
                                    <joint name="seg3_bx2" stiffness="0.106613" damping="0.0287854" axis="1 0 0"/>
                                    <geom class="visual" size="0.011 0.01125" pos="0 0 0.01125" type="cylinder" rgba="0.85 0.8 0.7 0.9"/>
                                    <site name="seg3_strip1_m2" size="0.0015" pos="0.011 0 0.01125" group="3" rgba="0.1 0.7 0.2 1"/>
                                    <site name="seg3_strip2_m2" size="0.0015" pos="0 0.011 0.01125" group="3" rgba="0.1 0.7 0.2 1"/>
                                    <site name="seg3_strip3_m2" size="0.0015" pos="-0.011 0 0.01125" group="3" rgba="0.1 0.7 0.2 1"/>
                                    <site name="seg3_strip4_m2" size="0.0015" pos="0 -0.011 0.01125" group="3" rgba="0.1 0.7 0.2 1"/>
                                    <body name="seg3_link3" pos="0 0 0.0225">
                                      <inertial pos="0 0 0.01125" mass="0.00646606" diaginertia="4.68385e-07 4.68385e-07 3.91196e-07"/>
                                      <joint name="seg3_ext3" type="slide" stiffness="6883.56" damping="1858.56"/>
                                      <joint name="seg3_bx3" stiffness="0.106613" damping="0.0287854" axis="1 0 0"/>
                                      <joint name="seg3_by3" stiffness="0.106613" damping="0.0287854" axis="0 1 0"/>
                                      <geom class="visual" size="0.011 0.01125" pos="0 0 0.01125" type="cylinder" rgba="0.85 0.8 0.7 0.9"/>
                                      <site name="seg3_strip1_m3" size="0.0015" pos="0.011 0 0.01125" group="3" rgba="0.1 0.7 0.2 1"/>
                                      <site name="seg3_strip2_m3" size="0.0015" pos="0 0.011 0.01125" group="3" rgba="0.1 0.7 0.2 1"/>
                                      <site name="seg3_strip3_m3" size="0.0015" pos="-0.011 0 0.01125" group="3" rgba="0.1 0.7 0.2 1"/>
                                      <site name="seg3_strip4_m3" size="0.0015" pos="0 -0.011 0.01125" group="3" rgba="0.1 0.7 0.2 1"/>
                                      <body name="seg3_link4" pos="0 0 0.0225">
                                        <inertial pos="0 0 0.005625" mass="0.00323303" diaginertia="1.31897e-07 1.31897e-07 1.95598e-07"/>
                                        <joint name="seg3_ext4" type="slide" stiffness="6883.56" damping="1858.56"/>
                                        <joint name="seg3_by4" stiffness="0.106613" damping="0.0287854" axis="0 1 0"/>
                                        <joint name="seg3_bx4" stiffness="0.106613" damping="0.0287854" axis="1 0 0"/>
                                        <geom class="visual" size="0.011 0.005625" pos="0 0 0.005625" type="cylinder" rgba="0.85 0.8 0.7 0.9"/>
                                        <site name="seg3_strip1_m4" size="0.0015" pos="0.011 0 0.005625" group="3" rgba="0.1 0.7 0.2 1"/>
                                        <site name="seg3_strip2_m4" size="0.0015" pos="0 0.011 0.005625" group="3" rgba="0.1 0.7 0.2 1"/>
                                        <site name="seg3_strip3_m4" size="0.0015" pos="-0.011 0 0.005625" group="3" rgba="0.1 0.7 0.2 1"/>
                                        <site name="seg3_strip4_m4" size="0.0015" pos="0 -0.011 0.005625" group="3" rgba="0.1 0.7 0.2 1"/>
                                        <body name="seg3_connector" pos="0 0 0.01125">
                                          <inertial pos="0 0 0" mass="0.01" diaginertia="3.55833e-07 3.55833e-07 6.05e-07"/>
                                          <geom class="visual" size="0.0121 0.004" type="cylinder" rgba="0.3 0.3 0.3 1"/>
                                          <site name="seg3_tip" size="0.003 0.003 0.003" type="box" rgba="0.9 0.1 0.1 1"/>
                                          <site name="seg3_strip1_b" size="0.0015" pos="0.011 0 0" group="3" rgba="0.1 0.7 0.2 1"/>
                                          <site name="seg3_strip2_b" size="0.0015" pos="0 0.011 0" group="3" rgba="0.1 0.7 0.2 1"/>
                                          <site name="seg3_strip3_b" size="0.0015" pos="-0.011 0 0" group="3" rgba="0.1 0.7 0.2 1"/>
                                          <site name="seg3_strip4_b" size="0.0015" pos="0 -0.011 0" group="3" rgba="0.1 0.7 0.2 1"/>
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
      <joint joint="seg1_ext1" coef="1"/>
      <joint joint="seg1_by1" coef="-0.0084"/>
      <joint joint="seg1_ext2" coef="1"/>
      <joint joint="seg1_by2" coef="-0.0084"/>
      <joint joint="seg1_ext3" coef="1"/>
      <joint joint="seg1_by3" coef="-0.0084"/>
      <joint joint="seg1_ext4" coef="1"/>
      <joint joint="seg1_by4" coef="-0.0084"/>
    </fixed>
    <fixed name="chamber2" springlength="0">
      <joint joint="seg1_ext1" coef="1"/>
      <joint joint="seg1_bx1" coef="0.0084"/>
      <joint joint="seg1_ext2" coef="1"/>
      <joint joint="seg1_bx2" coef="0.0084"/>
      <joint joint="seg1_ext3" coef="1"/>
      <joint joint="seg1_bx3" coef="0.0084"/>
      <joint joint="seg1_ext4" coef="1"/>
      <joint joint="seg1_bx4" coef="0.0084"/>
    </fixed>
    <fixed name="chamber3" springlength="0">
      <joint joint="seg1_ext1" coef="1"/>
      <joint joint="seg1_by1" coef="0.0084"/>
      <joint joint="seg1_ext2" coef="1"/>
      <joint joint="seg1_by2" coef="0.0084"/>
      <joint joint="seg1_ext3" coef="1"/>
      <joint joint="seg1_by3" coef="0.0084"/>
      <joint joint="seg1_ext4" coef="1"/>
      <joint joint="seg1_by4" coef="0.0084"/>
    </fixed>
    <fixed name="chamber4" springlength="0">
      <joint joint="seg1_ext1" coef="1"/>
      <joint joint="seg1_bx1" coef="-0.0084"/>
      <joint joint="seg1_ext2" coef="1"/>
      <joint joint="seg1_bx2" coef="-0.0084"/>
      <joint joint="seg1_ext3" coef="1"/>
      <joint joint="seg1_bx3" coef="-0.0084"/>
      <joint joint="seg1_ext4" coef="1"/>
      <joint joint="seg1_bx4" coef="-0.0084"/>
    </fixed>
    <fixed name="chamber5" springlength="0">
      <joint joint="seg2_ext1" coef="1"/>
      <joint joint="seg2_by1" coef="-0.0075"/>
      <joint joint="seg2_ext2" coef="1"/>
      <joint joint="seg2_by2" coef="-0.0075"/>
      <joint joint="seg2_ext3" coef="1"/>
      <joint joint="seg2_by3" coef="-0.0075"/>
      <joint joint="seg2_ext4" coef="1"/>
      <joint joint="seg2_by4" coef="-0.0075"/>
    </fixed>
    <fixed name="chamber6" springlength="0">
      <joint joint="seg2_ext1" coef="1"/>
      <joint joint="seg2_bx1" coef="0.0075"/>
      <joint joint="seg2_ext2" coef="1"/>
      <joint joint="seg2_bx2" coef="0.0075"/>
      <joint joint="seg2_ext3" coef="1"/>
      <joint joint="seg2_bx3" coef="0.0075"/>
      <joint joint="seg2_ext4" coef="1"/>
      <joint joint="seg2_bx4" coef="0.0075"/>
    </fixed>
    <fixed name="chamber7" springlength="0">
      <joint joint="seg2_ext1" coef="1"/>
      <joint joint="seg2_by1" coef="0.0075"/>
      <joint joint="seg2_ext2" coef="1"/>
      <joint joint="seg2_by2" coef="0.0075"/>
      <joint joint="seg2_ext3" coef="1"/>
      <joint joint="seg2_by3" coef="0.0075"/>
      <joint joint="seg2_ext4" coef="1"/>
      <joint joint="seg2_by4" coef="0.0075"/>
    </fixed>
    <fixed name="chamber8" springlength="0">
      <joint joint="seg2_ext1" coef="1"/>
      <joint joint="seg2_bx1" coef="-0.0075"/>
      <joint joint="seg2_ext2" coef="1"/>
      <joint joint="seg2_bx2" coef="-0.0075"/>
      <joint joint="seg2_ext3" coef="1"/>
      <joint joint="seg2_bx3" coef="-0.0075"/>
      <joint joint="seg2_ext4" coef="1"/>
      <joint joint="seg2_bx4" coef="-0.0075"/>
    </fixed>
    <fixed name="chamber9" springlength="0">
      <joint joint="seg3_ext1" coef="1"/>
      <joint joint="seg3_by1" coef="-0.0066"/>
      <joint joint="seg3_ext2" coef="1"/>
      <joint joint="seg3_by2" coef="-0.0066"/>
      <joint joint="seg3_ext3" coef="1"/>
      <joint joint="seg3_by3" coef="-0.0066"/>
      <joint joint="seg3_ext4" coef="1"/>
      <joint joint="seg3_by4" coef="-0.0066"/>
    </fixed>
    <fixed name="chamber10" springlength="0">
      <joint joint="seg3_ext1" coef="1"/>
      <joint joint="seg3_bx1" coef="0.0066"/>
      <joint joint="seg3_ext2" coef="1"/>
      <joint joint="seg3_bx2" coef="0.0066"/>
      <joint joint="seg3_ext3" coef="1"/>
      <joint joint="seg3_bx3" coef="0.0066"/>
      <joint joint="seg3_ext4" coef="1"/>
      <joint joint="seg3_bx4" coef="0.0066"/>
    </fixed>
    <fixed name="chamber11" springlength="0">
      <joint joint="seg3_ext1" coef="1"/>
      <joint joint="seg3_by1" coef="0.0066"/>
      <joint joint="seg3_ext2" coef="1"/>
      <joint joint="seg3_by2" coef="0.0066"/>
      <joint joint="seg3_ext3" coef="1"/>
      <joint joint="seg3_by3" coef="0.0066"/>
      <joint joint="seg3_ext4" coef="1"/>
      <joint joint="seg3_by4" coef="0.0066"/>
    </fixed>
    <fixed name="chamber12" springlength="0">
      <joint joint="seg3_ext1" coef="1"/>
      <joint joint="seg3_bx1" coef="-0.0066"/>
      <joint joint="seg3_ext2" coef="1"/>
      <joint joint="seg3_bx2" coef="-0.0066"/>
      <joint joint="seg3_ext3" coef="1"/>
      <joint joint="seg3_bx3" coef="-0.0066"/>
      <joint joint="seg3_ext4" coef="1"/>
      <joint joint="seg3_bx4" coef="-0.0066"/>
    </fixed>
    <spatial name="strip1" width="0.001" rgba="0.1 0.6 0.2 1" springlength="0.11">
      <site site="seg1_strip1_a"/>
      <site site="seg1_strip1_m0"/>
      <site site="seg1_strip1_m1"/>
      <site site="seg1_strip1_m2"/>
      <site site="seg1_strip1_m3"/>
      <site site="seg1_strip1_m4"/>
      <site site="seg1_strip1_b"/>
    </spatial>
    <spatial name="strip2" width="0.001" rgba="0.1 0.6 0.2 1" springlength="0.11">
      <site site="seg1_strip2_a"/>
      <site site="seg1_strip2_m0"/>
      <site site="seg1_strip2_m1"/>
      <site site="seg1_strip2_m2"/>
      <site site="seg1_strip2_m3"/>
      <site site="seg1_strip2_m4"/>
      <site site="seg1_strip2_b"/>
    </spatial>
    <spatial name="strip3" width="0.001" rgba="0.1 0.6 0.2 1" springlength="0.11">
      <site site="seg1_strip3_a"/>
      <site site="seg1_strip3_m0"/>
      <site site="seg1_strip3_m1"/>
      <site site="seg1_strip3_m2"/>
      <site site="seg1_strip3_m3"/>
      <site site="seg1_strip3_m4"/>
      <site site="seg1_strip3_b"/>
    </spatial>
    <spatial name="strip4" width="0.001" rgba="0.1 0.6 0.2 1" springlength="0.11">
      <site site="seg1_strip4_a"/>
      <site site="seg1_strip4_m0"/>
      <site site="seg1_strip4_m1"/>
      <site site="seg1_strip4_m2"/>
      <site site="seg1_strip4_m3"/>
      <site site="seg1_strip4_m4"/>
      <site site="seg1_strip4_b"/>
    </spatial>
    <spatial name="strip5" width="0.001" rgba="0.1 0.6 0.2 1" springlength="0.1">
      <site site="seg2_strip1_a"/>
      <site site="seg2_strip1_m0"/>
      <site site="seg2_strip1_m1"/>
      <site site="seg2_strip1_m2"/>
      <site site="seg2_strip1_m3"/>
      <site site="seg2_strip1_m4"/>
      <site site="seg2_strip1_b"/>
    </spatial>
    <spatial name="strip6" width="0.001" rgba="0.1 0.6 0.2 1" springlength="0.1">
      <site site="seg2_strip2_a"/>
      <site site="seg2_strip2_m0"/>
      <site site="seg2_strip2_m1"/>
      <site site="seg2_strip2_m2"/>
      <site site="seg2_strip2_m3"/>
      <site site="seg2_strip2_m4"/>
      <site site="seg2_strip2_b"/>
    </spatial>
    <spatial name="strip7" width="0.001" rgba="0.1 0.6 0.2 1" springlength="0.1">
      <site site="seg2_strip3_a"/>
      <site site="seg2_strip3_m0"/>
      <site site="seg2_strip3_m1"/>
      <site site="seg2_strip3_m2"/>
      <site site="seg2_strip3_m3"/>
      <site site="seg2_strip3_m4"/>
      <site site="seg2_strip3_b"/>
    </spatial>
    <spatial name="strip8" width="0.001" rgba="0.1 0.6 0.2 1" springlength="0.1">
      <site site="seg2_strip4_a"/>
      <site site="seg2_strip4_m0"/>
      <site site="seg2_strip4_m1"/>
      <site site="seg2_strip4_m2"/>
      <site site="seg2_strip4_m3"/>
      <site site="seg2_strip4_m4"/>
      <site site="seg2_strip4_b"/>
    </spatial>
    <spatial name="strip9" width="0.001" rgba="0.1 0.6 0.2 1" springlength="0.09">
      <site site="seg3_strip1_a"/>
      <site site="seg3_strip1_m0"/>
      <site site="seg3_strip1_m1"/>
      <site site="seg3_strip1_m2"/>
      <site site="seg3_strip1_m3"/>
      <site site="seg3_strip1_m4"/>
      <site site="seg3_strip1_b"/>
    </spatial>
    <spatial name="strip10" width="0.001" rgba="0.1 0.6 0.2 1" springlength="0.09">
      <site site="seg3_strip2_a"/>
      <site site="seg3_strip2_m0"/>
      <site site="seg3_strip2_m1"/>
      <site site="seg3_strip2_m2"/>
      <site site="seg3_strip2_m3"/>
      <site site="seg3_strip2_m4"/>
      <site site="seg3_strip2_b"/>
    </spatial>
    <spatial name="strip11" width="0.001" rgba="0.1 0.6 0.2 1" springlength="0.09">
      <site site="seg3_strip3_a"/>
      <site site="seg3_strip3_m0"/>
      <site site="seg3_strip3_m1"/>
      <site site="seg3_strip3_m2"/>
      <site site="seg3_strip3_m3"/>
      <site site="seg3_strip3_m4"/>
      <site site="seg3_strip3_b"/>
    </spatial>
    <spatial name="strip12" width="0.001" rgba="0.1 0.6 0.2 1" springlength="0.09">
      <site site="seg3_strip4_a"/>
      <site site="seg3_strip4_m0"/>
      <site site="seg3_strip4_m1"/>
      <site site="seg3_strip4_m2"/>
      <site site="seg3_strip4_m3"/>
      <site site="seg3_strip4_m4"/>
      <site site="seg3_strip4_b"/>
    </spatial>
  </tendon>

  <actuator>
    <general name="p1" tendon="chamber1" ctrlrange="0 120" ctrllimited="true" gear="0.100352"/>
    <general name="p2" tendon="chamber2" ctrlrange="0 120" ctrllimited="true" gear="0.100352"/>
    <general name="p3" tendon="chamber3" ctrlrange="0 120" ctrllimited="true" gear="0.100352"/>
    <general name="p4" tendon="chamber4" ctrlrange="0 120" ctrllimited="true" gear="0.100352"/>
    <general name="p5" tendon="chamber5" ctrlrange="0 120" ctrllimited="true" gear="0.08"/>
    <general name="p6" tendon="chamber6" ctrlrange="0 120" ctrllimited="true" gear="0.08"/>
    <general name="p7" tendon="chamber7" ctrlrange="0 120" ctrllimited="true" gear="0.08"/>
    <general name="p8" tendon="chamber8" ctrlrange="0 120" ctrllimited="true" gear="0.08"/>
    <general name="p9" tendon="chamber9" ctrlrange="0 120" ctrllimited="true" gear="0.061952"/>
    <general name="p10" tendon="chamber10" ctrlrange="0 120" ctrllimited="true" gear="0.061952"/>
    <general name="p11" tendon="chamber11" ctrlrange="0 120" ctrllimited="true" gear="0.061952"/>
    <general name="p12" tendon="chamber12" ctrlrange="0 120" ctrllimited="true" gear="0.061952"/>
  </actuator>

  <sensor>
    <framepos objtype="site" objname="base_sensor" reftype="site" refname="base_sensor" name="base_sensor_pos"/>
    <framequat objtype="site" objname="base_sensor" reftype="site" refname="base_sensor" name="base_sensor_quat"/>
    <framepos objtype="site" objname="seg1_tip" reftype="site" refname="base_sensor" name="seg1_tip_pos"/>
    <framequat objtype="site" objname="seg1_tip" reftype="site" refname="base_sensor" name="seg1_tip_quat"/>
    <framepos objtype="site" objname="seg2_tip" reftype="site" refname="base_sensor" name="seg2_tip_pos"/>
    <framequat objtype="site" objname="seg2_tip" reftype="site" refname="base_sensor" name="seg2_tip_quat"/>
    <framepos objtype="site" objname="seg3_tip" reftype="site" refname="base_sensor" name="seg3_tip_pos"/>
    <framequat objtype="site" objname="seg3_tip" reftype="site" refname="base_sensor" name="seg3_tip_quat"/>

    <tendonpos tendon="strip1" name="strip1_length"/>

    <tendonpos tendon="strip2" name="strip2_length"/>

    <tendonpos tendon="strip3" name="strip3_length"/>

    <tendonpos tendon="strip4" name="strip4_length"/>

    <tendonpos tendon="strip5" name="strip5_length"/>

    <tendonpos tendon="strip6" name="strip6_length"/>

    <tendonpos tendon="strip7" name="strip7_length"/>

    <tendonpos tendon="strip8" name="strip8_length"/>

    <tendonpos tendon="strip9" name="strip9_length"/>

    <tendonpos tendon="strip10" name="strip10_length"/>

    <tendonpos tendon="strip11" name="strip11_length"/>

    <tendonpos tendon="strip12" name="strip12_length"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0.000148156 0 0 0.000134391 0 0 0.000120625 0 0 0.000106859 0 0 9.6059e-05 0 0 8.46824e-05 0 0 7.33058e-05 0 0 6.19293e-05 0 0 4.65039e-05 0 0 3.72889e-05 0 0 2.80739e-05 0 0 1.88589e-05 0 0"/>
  </keyframe>
</mujoco>
