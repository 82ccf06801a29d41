<mujoco model="panda">
  <!-- Franka Emika Panda with the Franka hand, graspbench's primitive-geometry model. Kinematics, joint
    ranges, link masses and inertias, servo gains and the hand's layout are the numbers of MuJoCo
    Menagerie's franka_emika_panda/panda.xml (commit 1b428b08bb26ca6024e7b21e8ff21a59f847eb87,
    Apache-2.0); its meshes are not used (README.md). Frames: body "base" is the Panda's link0. -->
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.002" integrator="implicitfast"/>

  <default>
    <default class="panda">
      <joint armature="0.1" damping="1" axis="0 0 1" range="-2.8973 2.8973"/>
      <general dyntype="none" biastype="affine" ctrlrange="-2.8973 2.8973" forcerange="-87 87"/>
      <site group="4" rgba="1 0.3 0.1 1" size="0.006"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" material="white"/>
      </default>
      <default class="collision">
        <geom contype="1" conaffinity="1" group="3" rgba="0.6 0.2 0.2 0.5"/>
        <default class="pad">
          <geom type="box" size="0.0085 0.004 0.0085" friction="1.2 0.01 0.001" condim="4"/>
        </default>
      </default>
      <default class="finger">
        <!-- Damping 30 N s/m: the menagerie's 10 plus the 20 per jaw that a velocity term of 40 N s/m on the
          jaws' tendon (coefficients 0.5) would give. On the joint, implicitfast integrates it implicitly
          whatever the actuator's force limit does (README.md, "Jaw damping"). -->
        <joint axis="0 1 0" type="slide" range="0 0.04" armature="0" damping="30"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="white" rgba="0.95 0.95 0.95 1"/>
    <material name="black" rgba="0.25 0.25 0.25 1"/>
  </asset>

  <worldbody>
    <body name="base" childclass="panda">
      <inertial mass="0.629769" pos="-0.041018 -0.00014 0.049974"
        fullinertia="0.00315 0.00388 0.004285 8.2904e-7 0.00015 8.2299e-6"/>
      <geom class="visual" type="cylinder" size="0.07" fromto="0 0 0 0 0 0.14"/>
      <geom name="base_collision" class="collision" type="cylinder" size="0.07" fromto="0 0 0 0 0 0.14"/>
      <body name="link1" pos="0 0 0.333">
        <inertial mass="4.970684" pos="0.003875 0.002081 -0.04762"
          fullinertia="0.70337 0.70661 0.0091170 -0.00013900 0.0067720 0.019169"/>
        <joint name="joint1"/>
        <geom class="visual" type="capsule" size="0.06" fromto="0 0 -0.12 0 0 -0.02"/>
        <geom name="link1_collision" class="collision" type="capsule" size="0.06" fromto="0 0 -0.12 0 0 -0.02"/>
        <body name="link2" quat="1 -1 0 0">
          <inertial mass="0.646926" pos="-0.003141 -0.02872 0.003495"
            fullinertia="0.0079620 2.8110e-2 2.5995e-2 -3.925e-3 1.0254e-2 7.04e-4"/>
          <joint name="joint2" range="-1.7628 1.7628"/>
          <geom class="visual" type="capsule" size="0.06" fromto="0 0 -0.05 0 0 0.05"/>
          <geom name="shoulder_collision" class="collision" type="capsule" size="0.06" fromto="0 0 -0.05 0 0 0.05"/>
          <body name="link3" pos="0 -0.316 0" quat="1 1 0 0">
            <inertial mass="3.228604" pos="2.7518e-2 3.9252e-2 -6.6502e-2"
              fullinertia="3.7242e-2 3.6155e-2 1.083e-2 -4.761e-3 -1.1396e-2 -1.2805e-2"/>
            <joint name="joint3"/>
            <geom class="visual" type="capsule" size="0.06" fromto="0 0 -0.2 0 0 -0.05"/>
            <geom name="upper_arm_collision" class="collision" type="capsule" size="0.06"
              fromto="0 0 -0.2 0 0 -0.05"/>
            <body name="link4" pos="0.0825 0 0" quat="1 1 0 0">
              <inertial mass="3.587895" pos="-5.317e-2 1.04419e-1 2.7454e-2"
                fullinertia="2.5853e-2 1.9552e-2 2.8323e-2 7.796e-3 -1.332e-3 8.641e-3"/>
              <joint name="joint4" range="-3.0718 -0.0698"/>
              <geom class="visual" type="capsule" size="0.055" fromto="0 0 -0.05 0 0 0.05"/>
              <geom name="elbow_collision" class="collision" type="capsule" size="0.055" fromto="0 0 -0.05 0 0 0.05"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="1 -1 0 0">
                <inertial mass="1.225946" pos="-1.1953e-2 4.1065e-2 -3.8437e-2"
                  fullinertia="3.5549e-2 2.9474e-2 8.627e-3 -2.117e-3 -4.037e-3 2.29e-4"/>
                <joint name="joint5"/>
                <geom class="visual" type="capsule" size="0.05" fromto="0 0 -0.27 0 0 -0.11"/>
                <geom name="forearm_collision" class="collision" type="capsule" size="0.05"
                  fromto="0 0 -0.27 0 0 -0.11"/>
                <body name="link6" quat="1 1 0 0">
                  <inertial mass="1.666555" pos="6.0149e-2 -1.4117e-2 -1.0517e-2"
                    fullinertia="1.964e-3 4.354e-3 5.433e-3 1.09e-4 -1.158e-3 3.41e-4"/>
                  <joint name="joint6" range="-0.0175 3.7525"/>
                  <geom class="visual" type="capsule" size="0.045" fromto="0 0 -0.03 0 0 0.03"/>
                  <geom name="wrist_collision" class="collision" type="capsule" size="0.045" fromto="0 0 -0.03 0 0 0.03"/>
                  <body name="link7" pos="0.088 0 0" quat="1 1 0 0">
                    <inertial mass="7.35522e-01" pos="1.0517e-2 -4.252e-3 6.1597e-2"
                      fullinertia="1.2516e-2 1.0027e-2 4.815e-3 -4.28e-4 -1.196e-3 -7.41e-4"/>
                    <joint name="joint7"/>
                    <geom class="visual" type="cylinder" size="0.045" fromto="0 0 0.03 0 0 0.107"/>
                    <geom name="flange_collision" class="collision" type="cylinder" size="0.045"
                      fromto="0 0 0.03 0 0 0.107"/>
                    <site name="attachment_site" pos="0 0 0.107"/>
                    <body name="hand" pos="0 0 0.107" quat="0.9238795 0 0 -0.3826834">
                      <inertial mass="0.73" pos="-0.01 0 0.03" diaginertia="0.001 0.0025 0.0017"/>
                      <geom class="visual" type="box" size="0.02 0.1 0.03" pos="0 0 0.028" material="black"/>
                      <geom name="hand_collision" class="collision" type="box" size="0.02 0.1 0.03" pos="0 0 0.028"/>
                      <!-- The grasp frame: between the finger pads, z along the approach, x closing (across the jaws:
                        the fingers slide along the hand's y axis). -->
                      <site name="grasp_site" pos="0 0 0.1034" quat="0.7071068 0 0 0.7071068"/>
                      <body name="left_finger" pos="0 0 0.0584">
                        <inertial mass="0.015" pos="0 0 0" diaginertia="2.375e-6 2.375e-6 7.5e-7"/>
                        <joint name="finger_joint1" class="finger"/>
                        <geom class="visual" type="box" size="0.01 0.008 0.027" pos="0 0.012 0.027" material="black"/>
                        <geom name="left_finger_collision" class="collision" type="box" size="0.01 0.008 0.022"
                          pos="0 0.014 0.022"/>
                        <geom name="left_pad" class="pad" pos="0 0.0055 0.0445"/>
                      </body>
                      <body name="right_finger" pos="0 0 0.0584" quat="0 0 0 1">
                        <inertial mass="0.015" pos="0 0 0" diaginertia="2.375e-6 2.375e-6 7.5e-7"/>
                        <joint name="finger_joint2" class="finger"/>
                        <geom class="visual" type="box" size="0.01 0.008 0.027" pos="0 0.012 0.027" material="black"/>
                        <geom name="right_finger_collision" class="collision" type="box" size="0.01 0.008 0.022"
                          pos="0 0.014 0.022"/>
                        <geom name="right_pad" class="pad" pos="0 0.0055 0.0445"/>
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
    <fixed name="split">
      <joint joint="finger_joint1" coef="0.5"/>
      <joint joint="finger_joint2" coef="0.5"/>
    </fixed>
  </tendon>

  <equality>
    <joint joint1="finger_joint1" joint2="finger_joint2" solimp="0.95 0.99 0.001" solref="0.005 1"/>
  </equality>

  <actuator>
    <general class="panda" name="actuator1" joint="joint1" gainprm="4500" biasprm="0 -4500 -450"/>
    <general class="panda" name="actuator2" joint="joint2" gainprm="4500" biasprm="0 -4500 -450"
      ctrlrange="-1.7628 1.7628"/>
    <general class="panda" name="actuator3" joint="joint3" gainprm="3500" biasprm="0 -3500 -350"/>
    <general class="panda" name="actuator4" joint="joint4" gainprm="3500" biasprm="0 -3500 -350"
      ctrlrange="-3.0718 -0.0698"/>
    <general class="panda" name="actuator5" joint="joint5" gainprm="2000" biasprm="0 -2000 -200" forcerange="-12 12"/>
    <general class="panda" name="actuator6" joint="joint6" gainprm="2000" biasprm="0 -2000 -200" forcerange="-12 12"
      ctrlrange="-0.0175 3.7525"/>
    <general class="panda" name="actuator7" joint="joint7" gainprm="2000" biasprm="0 -2000 -200" forcerange="-12 12"/>
    <!-- The jaws: opening per finger 0-0.04 m on a 0-0.04 control, force limited to the grip force of the
      robot file (set by the physics model). No velocity term: the jaws' damping is on their joints. -->
    <general class="panda" name="actuator8" tendon="split" forcerange="-100 100" ctrlrange="-0.2 0.04"
      gainprm="1000 0 0" biasprm="0 -1000 0"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 0 0 -1.57079 0 1.57079 -0.7853 0.04 0.04"
      ctrl="0 0 0 -1.57079 0 1.57079 -0.7853 0.04"/>
  </keyframe>
</mujoco>
