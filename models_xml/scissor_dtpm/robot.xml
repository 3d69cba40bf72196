<mujoco model="scissor_dtpm">
  <compiler angle="radian"/>

  <option timestep="0.0005" integrator="implicitfast" jacobian="dense">
    <flag contact="disable"/>
  </option>

  <size nkey="1"/>

  <worldbody>
    <body name="base" quat="0.707107 0.707107 0 0">
      <geom name="fixed_platform" size="0.01 0.091" pos="0.091 0 0" quat="0.707107 0 -0.707107 0" type="capsule" contype="0" conaffinity="0" group="1" rgba="0.3 0.3 0.3 1" mass="0"/>
      <site name="A1" size="0.008" rgba="0.1 0.1 0.1 1"/>
      <site name="A2" size="0.008" pos="0.182 0 0" rgba="0.1 0.1 0.1 1"/>
      <body name="l1_u0">
        <joint name="servo1" ref="0.610865" armature="0.05" damping="0.05" axis="0 0 -1"/>
        <geom size="0.006 0.114" pos="-0.0933833 0.0653877 0" quat="0.707107 0.40558 0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.025"/>
        <site name="l1_u0_top" size="0.004" pos="-0.186767 0.130775 0"/>
        <body name="l1_v0" pos="-0.0933833 0.0653877 0">
          <joint name="l1_x0" solreflimit="0.002" solimplimit="0.9999 0.9999" range="-1.18682 1.5708" damping="0.05" limited="true"/>
          <geom size="0.006 0.114" quat="0.707107 0.40558 -0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.025"/>
          <site name="l1_v0_bot" size="0.004" pos="-0.0933833 -0.0653877 0"/>
          <site name="l1_v0_top" size="0.004" pos="0.0933833 0.0653877 0"/>
          <body name="l1_u1" pos="0.0933833 0.0653877 0">
            <joint name="l1_j2" damping="0.05"/>
            <geom size="0.006 0.114" pos="-0.0933833 0.0653877 0" quat="0.707107 0.40558 0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.025"/>
            <site name="l1_u1_top" size="0.004" pos="-0.186767 0.130775 0"/>
            <body name="l1_v1" pos="-0.0933833 0.0653877 0">
              <joint name="l1_x1" solreflimit="0.002" solimplimit="0.9999 0.9999" range="-1.18682 1.5708" damping="0.05" limited="true"/>
              <geom size="0.006 0.114" quat="0.707107 0.40558 -0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.025"/>
              <site name="l1_v1_bot" size="0.004" pos="-0.0933833 -0.0653877 0"/>
              <site name="l1_v1_top" size="0.004" pos="0.0933833 0.0653877 0"/>
              <body name="l1_u2" pos="0.0933833 0.0653877 0">
                <joint name="l1_j4" damping="0.05"/>
                <geom size="0.006 0.114" pos="-0.0933833 0.0653877 0" quat="0.707107 0.40558 0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.025"/>
                <site name="l1_u2_top" size="0.004" pos="-0.186767 0.130775 0"/>
                <body name="l1_v2" pos="-0.0933833 0.0653877 0">
                  <joint name="l1_x2" solreflimit="0.002" solimplimit="0.9999 0.9999" range="-1.18682 1.5708" damping="0.05" limited="true"/>
                  <geom size="0.006 0.114" quat="0.707107 0.40558 -0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.025"/>
                  <site name="l1_v2_bot" size="0.004" pos="-0.0933833 -0.0653877 0"/>
                  <site name="l1_v2_top" size="0.004" pos="0.0933833 0.0653877 0"/>
                  <body name="l1_u3" pos="0.0933833 0.0653877 0">
                    <joint name="l1_j6" damping="0.05"/>
                    <geom size="0.006 0.114" pos="-0.0933833 0.0653877 0" quat="0.707107 0.40558 0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.025"/>
                    <site name="l1_u3_top" size="0.004" pos="-0.186767 0.130775 0"/>
                    <body name="l1_v3" pos="-0.0933833 0.0653877 0">
                      <joint name="l1_x3" solreflimit="0.002" solimplimit="0.9999 0.9999" range="-1.18682 1.5708" damping="0.05" limited="true"/>
                      <geom size="0.006 0.114" quat="0.707107 0.40558 -0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.025"/>
                      <site name="l1_v3_bot" size="0.004" pos="-0.0933833 -0.0653877 0"/>
                      <site name="l1_v3_top" size="0.004" pos="0.0933833 0.0653877 0"/>
                      <body name="l1_u4" pos="0.0933833 0.0653877 0">
                        <joint name="l1_j8" damping="0.05"/>
                        <geom size="0.006 0.114" pos="-0.0933833 0.0653877 0" quat="0.707107 0.40558 0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.025"/>
                        <site name="l1_u4_top" size="0.004" pos="-0.186767 0.130775 0"/>
                        <body name="l1_v4" pos="-0.0933833 0.0653877 0">
                          <joint name="l1_x4" solreflimit="0.002" solimplimit="0.9999 0.9999" range="-1.18682 1.5708" damping="0.05" limited="true"/>
                          <geom size="0.006 0.114" quat="0.707107 0.40558 -0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.025"/>
                          <site name="l1_v4_bot" size="0.004" pos="-0.0933833 -0.0653877 0"/>
                          <site name="l1_v4_top" size="0.004" pos="0.0933833 0.0653877 0"/>
                          <body name="l1_u5" pos="0.0933833 0.0653877 0">
                            <joint name="l1_j10" damping="0.05"/>
                            <geom size="0.006 0.114" pos="-0.0933833 0.0653877 0" quat="0.707107 0.40558 0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.025"/>
                            <site name="l1_u5_top" size="0.004" pos="-0.186767 0.130775 0"/>
                            <body name="l1_v5" pos="-0.0933833 0.0653877 0">
                              <joint name="l1_x5" solreflimit="0.002" solimplimit="0.9999 0.9999" range="-1.18682 1.5708" damping="0.05" limited="true"/>
                              <geom size="0.006 0.114" quat="0.707107 0.40558 -0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.025"/>
                              <site name="l1_v5_bot" size="0.004" pos="-0.0933833 -0.0653877 0"/>
                              <site name="l1_v5_top" size="0.004" pos="0.0933833 0.0653877 0"/>
                              <body name="l1_u6" pos="0.0933833 0.0653877 0">
                                <joint name="l1_j12" damping="0.05"/>
                                <geom size="0.006 0.114" pos="-0.0933833 0.0653877 0" quat="0.707107 0.40558 0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.025"/>
                                <site name="l1_u6_top" size="0.004" pos="-0.186767 0.130775 0"/>
                                <body name="l1_v6" pos="-0.0933833 0.0653877 0">
                                  <joint name="l1_x6" solreflimit="0.002" solimplimit="0.9999 0.9999" range="-1.18682 1.5708" damping="0.05" limited="true"/>
                                  <geom size="0.006 0.114" quat="0.707107 0.40558 -0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.025"/>
                                  <site name="l1_v6_bot" size="0.004" pos="-0.0933833 -0.0653877 0"/>
                                  <site name="l1_v6_top" size="0.004" pos="0.0933833 0.0653877 0"/>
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
      <body name="l2_u0" pos="0.182 0 0">
        <joint name="servo2" ref="0.610865" armature="0.05" damping="0.05"/>
        <geom size="0.006 0.114" pos="0.0933833 0.0653877 0" quat="0.707107 0.40558 -0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.85 0.45 0.15 1" mass="0.025"/>
        <site name="l2_u0_top" size="0.004" pos="0.186767 0.130775 0"/>
        <body name="l2_v0" pos="0.0933833 0.0653877 0">
          <joint name="l2_x0" solreflimit="0.002" solimplimit="0.9999 0.9999" range="-1.5708 1.18682" damping="0.05" limited="true"/>
          <geom size="0.006 0.114" quat="0.707107 0.40558 0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.85 0.45 0.15 1" mass="0.025"/>
          <site name="l2_v0_bot" size="0.004" pos="0.0933833 -0.0653877 0"/>
          <site name="l2_v0_top" size="0.004" pos="-0.0933833 0.0653877 0"/>
          <body name="l2_u1" pos="-0.0933833 0.0653877 0">
            <joint name="l2_j2" damping="0.05"/>
            <geom size="0.006 0.114" pos="0.0933833 0.0653877 0" quat="0.707107 0.40558 -0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.85 0.45 0.15 1" mass="0.025"/>
            <site name="l2_u1_top" size="0.004" pos="0.186767 0.130775 0"/>
            <body name="l2_v1" pos="0.0933833 0.0653877 0">
              <joint name="l2_x1" solreflimit="0.002" solimplimit="0.9999 0.9999" range="-1.5708 1.18682" damping="0.05" limited="true"/>
              <geom size="0.006 0.114" quat="0.707107 0.40558 0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.85 0.45 0.15 1" mass="0.025"/>
              <site name="l2_v1_bot" size="0.004" pos="0.0933833 -0.0653877 0"/>
              <site name="l2_v1_top" size="0.004" pos="-0.0933833 0.0653877 0"/>
              <body name="l2_u2" pos="-0.0933833 0.0653877 0">
                <joint name="l2_j4" damping="0.05"/>
                <geom size="0.006 0.114" pos="0.0933833 0.0653877 0" quat="0.707107 0.40558 -0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.85 0.45 0.15 1" mass="0.025"/>
                <site name="l2_u2_top" size="0.004" pos="0.186767 0.130775 0"/>
                <body name="l2_v2" pos="0.0933833 0.0653877 0">
                  <joint name="l2_x2" solreflimit="0.002" solimplimit="0.9999 0.9999" range="-1.5708 1.18682" damping="0.05" limited="true"/>
                  <geom size="0.006 0.114" quat="0.707107 0.40558 0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.85 0.45 0.15 1" mass="0.025"/>
                  <site name="l2_v2_bot" size="0.004" pos="0.0933833 -0.0653877 0"/>
                  <site name="l2_v2_top" size="0.004" pos="-0.0933833 0.0653877 0"/>
                  <body name="l2_u3" pos="-0.0933833 0.0653877 0">
                    <joint name="l2_j6" damping="0.05"/>
                    <geom size="0.006 0.114" pos="0.0933833 0.0653877 0" quat="0.707107 0.40558 -0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.85 0.45 0.15 1" mass="0.025"/>
                    <site name="l2_u3_top" size="0.004" pos="0.186767 0.130775 0"/>
                    <body name="l2_v3" pos="0.0933833 0.0653877 0">
                      <joint name="l2_x3" solreflimit="0.002" solimplimit="0.9999 0.9999" range="-1.5708 1.18682" damping="0.05" limited="true"/>
                      <geom size="0.006 0.114" quat="0.707107 0.40558 0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.85 0.45 0.15 1" mass="0.025"/>
                      <site name="l2_v3_bot" size="0.004" pos="0.0933833 -0.0653877 0"/>
                      <site name="l2_v3_top" size="0.004" pos="-0.0933833 0.0653877 0"/>
                      <body name="l2_u4" pos="-0.0933833 0.0653877 0">
                        <joint name="l2_j8" damping="0.05"/>
                        <geom size="0.006 0.114" pos="0.0933833 0.0653877 0" quat="0.707107 0.40558 -0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.85 0.45 0.15 1" mass="0.025"/>
                        <site name="l2_u4_top" size="0.004" pos="0.186767 0.130775 0"/>
                        <body name="l2_v4" pos="0.0933833 0.0653877 0">
                          <joint name="l2_x4" solreflimit="0.002" solimplimit="0.9999 0.9999" range="-1.5708 1.18682" damping="0.05" limited="true"/>
                          <geom size="0.006 0.114" quat="0.707107 0.40558 0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.85 0.45 0.15 1" mass="0.025"/>
                          <site name="l2_v4_bot" size="0.004" pos="0.0933833 -0.0653877 0"/>
                          <site name="l2_v4_top" size="0.004" pos="-0.0933833 0.0653877 0"/>
                          <body name="l2_u5" pos="-0.0933833 0.0653877 0">
                            <joint name="l2_j10" damping="0.05"/>
                            <geom size="0.006 0.114" pos="0.0933833 0.0653877 0" quat="0.707107 0.40558 -0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.85 0.45 0.15 1" mass="0.025"/>
                            <site name="l2_u5_top" size="0.004" pos="0.186767 0.130775 0"/>
                            <body name="l2_v5" pos="0.0933833 0.0653877 0">
                              <joint name="l2_x5" solreflimit="0.002" solimplimit="0.9999 0.9999" range="-1.5708 1.18682" damping="0.05" limited="true"/>
                              <geom size="0.006 0.114" quat="0.707107 0.40558 0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.85 0.45 0.15 1" mass="0.025"/>
                              <site name="l2_v5_bot" size="0.004" pos="0.0933833 -0.0653877 0"/>
                              <site name="l2_v5_top" size="0.004" pos="-0.0933833 0.0653877 0"/>
                              <body name="l2_u6" pos="-0.0933833 0.0653877 0">
                                <joint name="l2_j12" damping="0.05"/>
                                <geom size="0.006 0.114" pos="0.0933833 0.0653877 0" quat="0.707107 0.40558 -0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.85 0.45 0.15 1" mass="0.025"/>
                                <site name="l2_u6_top" size="0.004" pos="0.186767 0.130775 0"/>
                                <body name="l2_v6" pos="0.0933833 0.0653877 0">
                                  <joint name="l2_x6" solreflimit="0.002" solimplimit="0.9999 0.9999" range="-1.5708 1.18682" damping="0.05" limited="true"/>
                                  <geom size="0.006 0.114" quat="0.707107 0.40558 0.579228 0" type="capsule" contype="0" conaffinity="0" rgba="0.85 0.45 0.15 1" mass="0.025"/>
                                  <site name="l2_v6_bot" size="0.004" pos="0.0933833 -0.0653877 0"/>
                                  <site name="l2_v6_top" size="0.004" pos="-0.0933833 0.0653877 0"/>
                                </body>
                              </body>
                            </body>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                  <body name="c_link" pos="-0.0933833 0.0653877 0">
                    <joint name="c_link_c2" damping="0.05"/>
                    <geom name="c_link" size="0.005 0.091" pos="-0.091 0 0" quat="0.707107 0 0.707107 0" type="capsule" contype="0" conaffinity="0" rgba="0.4 0.4 0.4 1" mass="0.03"/>
                    <site name="c_link_c1" size="0.004" pos="-0.182 0 0"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="platform" pos="0.091 0.915428 0">
        <joint name="platform_x" type="slide" damping="0.05" axis="1 0 0"/>
        <joint name="platform_y" type="slide" damping="0.05" axis="0 1 0"/>
        <geom name="platform" size="0.091 0.012 0.02" type="box" contype="0" conaffinity="0" rgba="0.25 0.25 0.25 1" mass="0.15"/>
        <site name="platform_b1" size="0.004" pos="-0.091 0 0"/>
        <site name="platform_b2" size="0.004" pos="0.091 0 0"/>
        <site name="platform_center" size="0.006" rgba="0.9 0.1 0.1 1"/>
        <body name="load" pos="0 0.03 0">
          <site name="load_sensor" pos="0 -0.015 0"/>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
    <connect name="close_l1_u0_top" site1="l1_u0_top" site2="l1_v1_bot" solref="0.002" solimp="0.9999 0.9999"/>
    <connect name="close_l1_u1_top" site1="l1_u1_top" site2="l1_v2_bot" solref="0.002" solimp="0.9999 0.9999"/>
    <connect name="close_l1_u2_top" site1="l1_u2_top" site2="l1_v3_bot" solref="0.002" solimp="0.9999 0.9999"/>
    <connect name="close_l1_u3_top" site1="l1_u3_top" site2="l1_v4_bot" solref="0.002" solimp="0.9999 0.9999"/>
    <connect name="close_l1_u4_top" site1="l1_u4_top" site2="l1_v5_bot" solref="0.002" solimp="0.9999 0.9999"/>
    <connect name="close_l1_u5_top" site1="l1_u5_top" site2="l1_v6_bot" solref="0.002" solimp="0.9999 0.9999"/>
    <connect name="close_l2_u0_top" site1="l2_u0_top" site2="l2_v1_bot" solref="0.002" solimp="0.9999 0.9999"/>
    <connect name="close_l2_u1_top" site1="l2_u1_top" site2="l2_v2_bot" solref="0.002" solimp="0.9999 0.9999"/>
    <connect name="close_l2_u2_top" site1="l2_u2_top" site2="l2_v3_bot" solref="0.002" solimp="0.9999 0.9999"/>
    <connect name="close_l2_u3_top" site1="l2_u3_top" site2="l2_v4_bot" solref="0.002" solimp="0.9999 0.9999"/>
    <connect name="close_l2_u4_top" site1="l2_u4_top" site2="l2_v5_bot" solref="0.002" solimp="0.9999 0.9999"/>
    <connect name="close_l2_u5_top" site1="l2_u5_top" site2="l2_v6_bot" solref="0.002" solimp="0.9999 0.9999"/>
    <connect name="close_platform_b1" site1="platform_b1" site2="l1_v6_top" solref="0.002" solimp="0.9999 0.9999"/>
    <connect name="close_platform_b2" site1="platform_b2" site2="l2_v6_top" solref="0.002" solimp="0.9999 0.9999"/>
    <connect name="close_c_link_c1" site1="c_link_c1" site2="l1_v2_top" solref="0.002" solimp="0.9999 0.9999"/>
  </equality>

  <actuator>
    <general name="servo1" joint="servo1" ctrlrange="0.0872665 1.13446" ctrllimited="true" forcelimited="true" forcerange="-40 40" input="pos" biastype="affine" gainprm="20000" biasprm="0 -20000 -60"/>
    <general name="servo2" joint="servo2" ctrlrange="0.0872665 1.13446" ctrllimited="true" forcelimited="true" forcerange="-40 40" input="pos" biastype="affine" gainprm="20000" biasprm="0 -20000 -60"/>
  </actuator>

  <sensor>
    <framepos objtype="site" objname="platform_center" reftype="site" refname="A1" name="platform_pos"/>
    <jointpos joint="servo1" name="encoder1"/>
    <jointpos joint="servo2" name="encoder2"/>
    <force site="load_sensor" name="load_force"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0.610701 -0.000329507 0.000330335 -0.000330676 0.000331766 -0.000332397 0.000332968 -0.000333597 0.000333961 -0.000334368 0.000334569 -0.000334798 0.000334882 -0.000334982 0.610701 0.000329661 -0.000330487 0.000330826 -0.00033186 0.000332458 -0.000332971 0.000333536 -0.000333881 0.000334267 -0.000334467 0.000334696 -0.00033478 0.00033488 -0.000166322 -3.8386e-08 -0.000217631" ctrl="0.610865 0.610865"/>
  </keyframe>
</mujoco>
