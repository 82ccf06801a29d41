<mujoco model="lwa4">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.002" integrator="implicitfast"/>

  <default>
    <default class="lwa4">
      <joint axis="0 0 1"/>
      <site group="4" rgba="1 0.3 0.1 1" size="0.006"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" material="module"/>
        <default class="visual_link">
          <geom material="link"/>
        </default>
        <default class="visual_finger">
          <geom material="finger"/>
        </default>
      </default>
      <default class="collision">
        <geom contype="1" conaffinity="1" group="3" rgba="0.6 0.2 0.2 0.5"/>
        <default class="collision_finger">
          <geom friction="1.2 0.01 0.001" condim="4"/>
        </default>
      </default>
      <default class="size1">
        <joint armature="0.3" damping="80"/>
        <position kp="4000"/>
      </default>
      <default class="size2">
        <joint armature="0.2" damping="40"/>
        <position kp="2000"/>
      </default>
      <default class="size3">
        <joint armature="0.05" damping="8"/>
        <position kp="300"/>
      </default>
      <default class="finger">
        <joint axis="0 -1 0" range="-1.5708 1.5708" armature="0.002" damping="0.4"/>
        <position kp="20" ctrlrange="-1.5708 1.5708" forcerange="-2 2"/>
        <default class="thumb">
          <joint axis="0 1 0"/>
        </default>
      </default>
    </default>
  </default>

  <asset>
    <material name="module" rgba="0.22 0.24 0.27 1"/>
    <material name="link" rgba="0.78 0.79 0.80 1"/>
    <material name="finger" rgba="0.35 0.36 0.38 1"/>
  </asset>

  <worldbody>
    <body name="base" childclass="lwa4">
      <inertial pos="0 0 0.04" mass="2.0" diaginertia="0.0029 0.0029 0.0036"/>
      <geom class="visual" type="cylinder" size="0.06" fromto="0 0 0 0 0 0.08"/>
      <geom name="base_collision" class="collision" type="cylinder" size="0.06" fromto="0 0 0 0 0 0.08"/>
      <body name="link1">
        <inertial pos="0 0 0.14" mass="3.6" diaginertia="0.01524 0.01524 0.00648"/>
        <joint name="joint1" class="size1" range="-3.1216 3.1216"/>
        <geom class="visual_link" type="cylinder" size="0.06" fromto="0 0 0.08 0 0 0.132"/>
        <geom name="link1_collision" class="collision" type="cylinder" size="0.06" fromto="0 0 0.08 0 0 0.132"/>
        <body name="link2" pos="0 0 0.24" quat="0.5 -0.5 -0.5 -0.5">
          <inertial pos="0 0 0" mass="2.0" diaginertia="0.00338 0.00338 0.00338"/>
          <joint name="joint2" class="size1" range="-2.12 2.12"/>
          <geom class="visual" type="sphere" size="0.07"/>
          <geom name="shoulder_collision" class="collision" type="sphere" size="0.07"/>
          <body name="link3" quat="0.5 0.5 0.5 0.5">
            <inertial pos="0 0 0.16" mass="2.0" diaginertia="0.01307 0.01307 0.0036"/>
            <joint name="joint3" class="size2" range="-3.1216 3.1216"/>
            <geom class="visual_link" type="cylinder" size="0.06" fromto="0 0 0.108 0 0 0.24"/>
            <geom name="upper_arm_collision" class="collision" type="cylinder" size="0.06"
              fromto="0 0 0.108 0 0 0.24"/>
            <body name="link4" pos="0 0 0.328" quat="0.5 -0.5 -0.5 -0.5">
              <inertial pos="0 0 0" mass="1.2" diaginertia="0.001728 0.001728 0.001728"/>
              <joint name="joint4" class="size2" range="-2.16 2.16"/>
              <geom class="visual" type="sphere" size="0.07"/>
              <geom name="elbow_collision" class="collision" type="sphere" size="0.07"/>
              <body name="link5" quat="0.5 0.5 0.5 0.5">
                <inertial pos="0 0 0.17" mass="1.2" diaginertia="0.007 0.007 0.0015"/>
                <joint name="joint5" class="size3" range="-3.1216 3.1216"/>
                <!-- The forearm stops 83 mm short of the wrist centre (a 33 mm neck before the wrist sphere) so
                  the flange clears it at |q6| = 2.07 rad (4.9 mm): no link5-link7 exclusion needed. -->
                <geom class="visual_link" type="cylinder" size="0.048" fromto="0 0 0.1 0 0 0.24"/>
                <geom name="forearm_collision" class="collision" type="cylinder" size="0.048"
                  fromto="0 0 0.1 0 0 0.24"/>
                <body name="link6" pos="0 0 0.323" quat="0.5 -0.5 -0.5 -0.5">
                  <inertial pos="0 0 0" mass="1.9" diaginertia="0.0019 0.0019 0.0019"/>
                  <joint name="joint6" class="size3" range="-2.07 2.07"/>
                  <geom class="visual" type="sphere" size="0.05"/>
                  <geom name="wrist_collision" class="collision" type="sphere" size="0.05"/>
                  <body name="link7" quat="0.5 0.5 0.5 0.5">
                    <inertial pos="0 0 0.064" mass="0.05" diaginertia="3.2e-05 3.2e-05 5.1e-05"/>
                    <joint name="joint7" class="size3" range="-2.94 2.94"/>
                    <geom class="visual" type="cylinder" size="0.045" fromto="0 0 0.045 0 0 0.0824"/>
                    <geom name="flange_collision" class="collision" type="cylinder" size="0.045"
                      fromto="0 0 0.045 0 0 0.0824"/>
                    <site name="attachment_site" pos="0 0 0.0824"/>
                    <body name="palm" pos="0 0 0.0824">
                      <inertial pos="0 0 0.037" mass="1.5" diaginertia="0.00152 0.00152 0.00166"/>
                      <geom class="visual" type="cylinder" size="0.047" fromto="0 0 0 0 0 0.0745"/>
                      <geom name="palm_collision" class="collision" type="cylinder" size="0.047"
                        fromto="0 0 0 0 0 0.0745"/>
                      <site name="grasp_site" pos="0 0 0.15"/>
                      <body name="finger1_proximal" pos="0.019 0.033 0.0745">
                        <inertial pos="0 0 0.043" mass="0.08" diaginertia="5.4e-05 5.4e-05 7.8e-06"/>
                        <joint name="finger1_proximal" class="finger"/>
                        <geom class="visual_finger" type="cylinder" size="0.014" fromto="0 0 0 0 0 0.0865"/>
                        <geom name="finger1_proximal_collision" class="collision_finger" type="cylinder"
                          size="0.014" fromto="0 0 0 0 0 0.0865"/>
                        <body name="finger1_distal" pos="0 0 0.0865">
                          <inertial pos="0 0 0.029" mass="0.07" diaginertia="2.2e-05 2.2e-05 5.0e-06"/>
                          <joint name="finger1_distal" class="finger"/>
                          <geom class="visual_finger" type="cylinder" size="0.012" fromto="0 0 0 0 0 0.0465"/>
                          <geom class="visual_finger" type="sphere" size="0.012" pos="0 0 0.0465"/>
                          <geom name="finger1_distal_collision" class="collision_finger" type="cylinder"
                            size="0.012" fromto="0 0 0 0 0 0.0465"/>
                          <geom name="finger1_tip_collision" class="collision_finger" type="sphere"
                            size="0.012" pos="0 0 0.0465"/>
                          <site name="finger1_tip" pos="-0.012 0 0.0465"/>
                        </body>
                      </body>
                      <body name="finger2_proximal" pos="0.019 -0.033 0.0745">
                        <inertial pos="0 0 0.043" mass="0.08" diaginertia="5.4e-05 5.4e-05 7.8e-06"/>
                        <joint name="finger2_proximal" class="finger"/>
                        <geom class="visual_finger" type="cylinder" size="0.014" fromto="0 0 0 0 0 0.0865"/>
                        <geom name="finger2_proximal_collision" class="collision_finger" type="cylinder"
                          size="0.014" fromto="0 0 0 0 0 0.0865"/>
                        <body name="finger2_distal" pos="0 0 0.0865">
                          <inertial pos="0 0 0.029" mass="0.07" diaginertia="2.2e-05 2.2e-05 5.0e-06"/>
                          <joint name="finger2_distal" class="finger"/>
                          <geom class="visual_finger" type="cylinder" size="0.012" fromto="0 0 0 0 0 0.0465"/>
                          <geom class="visual_finger" type="sphere" size="0.012" pos="0 0 0.0465"/>
                          <geom name="finger2_distal_collision" class="collision_finger" type="cylinder"
                            size="0.012" fromto="0 0 0 0 0 0.0465"/>
                          <geom name="finger2_tip_collision" class="collision_finger" type="sphere"
                            size="0.012" pos="0 0 0.0465"/>
                          <site name="finger2_tip" pos="-0.012 0 0.0465"/>
                        </body>
                      </body>
                      <body name="thumb_proximal" pos="-0.038 0 0.0745">
                        <inertial pos="0 0 0.043" mass="0.08" diaginertia="5.4e-05 5.4e-05 7.8e-06"/>
                        <joint name="thumb_proximal" class="thumb"/>
                        <geom class="visual_finger" type="cylinder" size="0.014" fromto="0 0 0 0 0 0.0865"/>
                        <geom name="thumb_proximal_collision" class="collision_finger" type="cylinder"
                          size="0.014" fromto="0 0 0 0 0 0.0865"/>
                        <body name="thumb_distal" pos="0 0 0.0865">
                          <inertial pos="0 0 0.029" mass="0.07" diaginertia="2.2e-05 2.2e-05 5.0e-06"/>
                          <joint name="thumb_distal" class="thumb"/>
                          <geom class="visual_finger" type="cylinder" size="0.012" fromto="0 0 0 0 0 0.0465"/>
                          <geom class="visual_finger" type="sphere" size="0.012" pos="0 0 0.0465"/>
                          <geom name="thumb_distal_collision" class="collision_finger" type="cylinder"
                            size="0.012" fromto="0 0 0 0 0 0.0465"/>
                          <geom name="thumb_tip_collision" class="collision_finger" type="sphere"
                            size="0.012" pos="0 0 0.0465"/>
                          <site name="thumb_tip" pos="0.012 0 0.0465"/>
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

  <actuator>
    <!-- ctrlrange = joint range, forcerange = URDF effort. URDF velocity limits [rad/s], which MuJoCo
      has no field for and which a controller must respect by interpolating set points:
      joint1 0.436, joint2 0.436, joint3 0.419, joint4 0.419, joint5 0.436, joint6 1.257, joint7 1.257. -->
    <position name="actuator1" class="size1" joint="joint1" ctrlrange="-3.1216 3.1216" forcerange="-216 216"/>
    <position name="actuator2" class="size1" joint="joint2" ctrlrange="-2.12 2.12" forcerange="-216 216"/>
    <position name="actuator3" class="size2" joint="joint3" ctrlrange="-3.1216 3.1216" forcerange="-81.5 81.5"/>
    <position name="actuator4" class="size2" joint="joint4" ctrlrange="-2.16 2.16" forcerange="-81.5 81.5"/>
    <position name="actuator5" class="size3" joint="joint5" ctrlrange="-3.1216 3.1216" forcerange="-20.7 20.7"/>
    <position name="actuator6" class="size3" joint="joint6" ctrlrange="-2.07 2.07" forcerange="-15 15"/>
    <position name="actuator7" class="size3" joint="joint7" ctrlrange="-2.94 2.94" forcerange="-15 15"/>
    <position name="hand_actuator1" class="finger" joint="finger1_proximal"/>
    <position name="hand_actuator2" class="finger" joint="finger1_distal"/>
    <position name="hand_actuator3" class="finger" joint="finger2_proximal"/>
    <position name="hand_actuator4" class="finger" joint="finger2_distal"/>
    <position name="hand_actuator5" class="thumb" joint="thumb_proximal"/>
    <position name="hand_actuator6" class="thumb" joint="thumb_distal"/>
  </actuator>

  <keyframe>
    <key name="home"
      qpos="0 0.3 0 1.6 0 1.2 0 -0.3914 0.3914 -0.3914 0.3914 -0.1626 0.1626"
      ctrl="0 0.3 0 1.6 0 1.2 0 -0.3914 0.3914 -0.3914 0.3914 -0.1626 0.1626"/>
  </keyframe>
</mujoco>
