<!--
  Franka Research 3 + Franka Hand, primitive geometry, torque-controlled arm.
  Every number comes from ../../../../shared/robot/FR3_FACTS.md (section numbers below):
  kinematics 1.1/1.2, current joint limits 2.1, joint dynamics 2.2, inertials 3.1/3.2 (menagerie hand,
  0.73 kg), collision primitives 4.3, finger pads and coupling 5. No floor: scenes attach this model.
-->
<mujoco model="fr3_hand">
  <compiler angle="radian" autolimits="true"/>
  <!-- implicitfast: supported by the mj_step1 / mj_step2 split the C++ controller uses (RK4 is not). -->
  <option timestep="0.001" integrator="implicitfast"/>

  <default>
    <default class="fr3">
      <joint type="hinge" axis="0 0 1" damping="0.21" armature="0.195" frictionloss="1.137"/>
      <geom type="capsule" group="0" density="0" contype="1" conaffinity="1" rgba="0.95 0.95 0.95 1"/>
      <motor ctrllimited="true" ctrlrange="-87 87"/>
      <default class="wrist">
        <joint armature="0.074"/>
        <motor ctrlrange="-12 12"/>
      </default>
    </default>
    <default class="hand">
      <geom type="box" group="0" density="0" contype="1" conaffinity="1" rgba="0.25 0.25 0.25 1"/>
      <joint type="slide" axis="0 1 0" range="0 0.04" armature="0.1" damping="300"/>
      <!-- Rubber pads: priority 1 so their stiff contact parameters win against any object, otherwise
           the 70 N squeeze sinks the soft default contact by millimetres and the grip slides. -->
      <default class="pad">
        <geom rgba="0.1 0.1 0.1 1" priority="1" friction="1 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="fr3_link0" childclass="fr3">
      <inertial pos="-0.0172 0.0004 0.0745" mass="2.3966" fullinertia="0.0090 0.0115 0.0085 0 0.0020 0"/>
      <geom name="link0_c0" type="box" pos="-0.0413 0 0.07" size="0.113 0.0947 0.07"/>
      <body name="fr3_link1" pos="0 0 0.333">
        <inertial pos="4.128e-07 -0.0181251 -0.0386036" quat="0.998098 -0.0605364 0.00380499 0.0110109"
                  mass="2.92747" diaginertia="0.0239286 0.0227246 0.00610634"/>
        <joint name="fr3_joint1" range="-2.9007 2.9007"/>
        <geom name="link1_c0" fromto="0 -0.003 -0.158 0 -0.025 -0.06" size="0.067"/>
        <geom name="link1_c1" fromto="0 -0.019 -0.004 0 -0.073 -0.005" size="0.0615"/>
        <geom name="link1_c2" fromto="0 -0.0765 -0.089 0 -0.0805 -0.064" size="0.049"/>
        <body name="fr3_link2" quat="0.7071068 -0.7071068 0 0">
          <inertial pos="0.00318289 -0.0743222 0.00881461" quat="0.502599 0.584437 -0.465998 0.434366"
                    mass="2.93554" diaginertia="0.0629567 0.0411924 0.0246371"/>
          <joint name="fr3_joint2" range="-1.8361 1.8361"/>
          <geom name="link2_c0" fromto="0 -0.003 0.016 0 -0.004 0.074" size="0.06"/>
          <geom name="link2_c1" fromto="0 -0.061 0.027 0 -0.159 0.004" size="0.068"/>
          <geom name="link2_c2" fromto="0 -0.072 0.083 0 -0.066 0.084" size="0.05"/>
          <body name="fr3_link3" pos="0 -0.316 0" quat="0.7071068 0.7071068 0 0">
            <inertial pos="0.0407016 -0.00482006 -0.0289731" quat="0.921025 -0.244161 0.155272 0.260745"
                      mass="2.2449" diaginertia="0.0267409 0.0189869 0.0171587"/>
            <joint name="fr3_joint3" range="-2.9007 2.9007"/>
            <geom name="link3_c0" fromto="0.001 0.001 -0.084 0.006 0.001 -0.053" size="0.0665"/>
            <geom name="link3_c1" fromto="0.075 0.014 -0.004 0.082 0.05 -0.003" size="0.0645"/>
            <geom name="link3_c2" fromto="0.053 0.026 -0.072 0.034 0.046 -0.043" size="0.058"/>
            <body name="fr3_link4" pos="0.0825 0 0" quat="0.7071068 0.7071068 0 0">
              <inertial pos="-0.0459101 0.0630493 -0.00851879" quat="0.438018 0.803311 0.00937812 0.403414"
                        mass="2.6156" diaginertia="0.05139 0.0372717 0.0160047"/>
              <joint name="fr3_joint4" range="-3.0770 -0.1169"/>
              <geom name="link4_c0" fromto="-0.004 0.004 0.014 -0.007 0.002 0.06" size="0.062"/>
              <geom name="link4_c1" fromto="-0.067 0.041 0.015 -0.079 0.098 0.002" size="0.064"/>
              <geom name="link4_c2" fromto="-0.037 0.065 0.075 -0.011 0.079 0.002" size="0.0395"/>
              <body name="fr3_link5" pos="-0.0825 0.384 0" quat="0.7071068 -0.7071068 0 0" childclass="wrist">
                <inertial pos="-0.00160396 0.0292536 -0.0972966" quat="0.919031 0.125604 0.0751531 -0.366003"
                          mass="2.32712" diaginertia="0.0579335 0.0449144 0.0130634"/>
                <joint name="fr3_joint5" range="-2.8763 2.8763" frictionloss="0.763"/>
                <geom name="link5_c0" fromto="0 0 -0.241 0 0.0085 -0.2155" size="0.0575"/>
                <geom name="link5_c1" fromto="0 0.045 -0.181 0 0.078 -0.1435" size="0.0445"/>
                <geom name="link5_c2" fromto="0 0.098 -0.085 0 0.101 -0.055" size="0.035"/>
                <geom name="link5_c3" fromto="0 0.045 0.001 0 0.0875 -0.002" size="0.056"/>
                <body name="fr3_link6" quat="0.7071068 0.7071068 0 0">
                  <inertial pos="0.0597131 -0.0410295 -0.0101693" quat="0.621301 0.552665 0.510011 0.220081"
                            mass="1.81704" diaginertia="0.0175039 0.0161123 0.00193529"/>
                  <joint name="fr3_joint6" range="0.4398 4.6216" frictionloss="0.44"/>
                  <geom name="link6_c0" fromto="0.011 0.002 0.004 0.012 0.001 0.008" size="0.062"/>
                  <geom name="link6_c1" fromto="0.079 -0.031 0.003 0.0735 0.038 0.005" size="0.057"/>
                  <body name="fr3_link7" pos="0.088 0 0" quat="0.7071068 0.7071068 0 0">
                    <inertial pos="0.00452258 0.00862619 -0.0161633" quat="0.727579 0.0978688 -0.24906 0.63168"
                              mass="0.627143" diaginertia="0.000223836 0.000223642 5.64132e-07"/>
                    <joint name="fr3_joint7" range="-3.0508 3.0508" frictionloss="0.248"/>
                    <geom name="link7_c0" type="cylinder" fromto="0 0 0.052 0 0 0.107" size="0.0441"/>
                    <geom name="link7_c1" fromto="-0.0127 -0.0127 0.08 0.0388 0.0388 0.08" size="0.0436"/>
                    <site name="flange" pos="0 0 0.107" size="0.005" rgba="1 0 0 1" group="4"/>
                    <!-- Franka convention: the hand frame is Rz(-45 deg) from the flange (FR3_FACTS 1.2). -->
                    <body name="hand" pos="0 0 0.107" quat="0.9238795 0 0 -0.3826834" childclass="hand">
                      <inertial pos="-0.01 0 0.03" mass="0.73" diaginertia="0.001 0.0025 0.0017"/>
                      <geom name="hand_c0" pos="0 -0.0018 0.02" size="0.0316 0.1022 0.046"/>
                      <site name="tcp" pos="0 0 0.1034" size="0.005" rgba="0 1 0 1" group="4"/>
                      <body name="left_finger" pos="0 0 0.0584">
                        <inertial pos="0 0 0" mass="0.015" diaginertia="2.375e-6 2.375e-6 7.5e-7"/>
                        <joint name="finger_joint1"/>
                        <geom name="left_finger_mount" pos="0 0.0185 0.011" size="0.011 0.0075 0.01"/>
                        <geom name="left_finger_sledge" pos="0 0.0068 0.0022" size="0.011 0.0044 0.0019"/>
                        <geom name="left_finger_diagonal" pos="0 0.0159 0.02835" quat="0.9659258 0.2588190 0 0"
                              size="0.00875 0.0035 0.01175"/>
                        <geom name="left_pad1" class="pad" pos="0 0.0055 0.0445" size="0.0085 0.004 0.0085"/>
                        <geom name="left_pad2" class="pad" pos="0.0055 0.002 0.05" size="0.003 0.002 0.003"/>
                        <geom name="left_pad3" class="pad" pos="-0.0055 0.002 0.05" size="0.003 0.002 0.003"/>
                        <geom name="left_pad4" class="pad" pos="0.0055 0.002 0.0395" size="0.003 0.002 0.0035"/>
                        <geom name="left_pad5" class="pad" pos="-0.0055 0.002 0.0395" size="0.003 0.002 0.0035"/>
                      </body>
                      <body name="right_finger" pos="0 0 0.0584" quat="0 0 0 1">
                        <inertial pos="0 0 0" mass="0.015" diaginertia="2.375e-6 2.375e-6 7.5e-7"/>
                        <joint name="finger_joint2"/>
                        <geom name="right_finger_mount" pos="0 0.0185 0.011" size="0.011 0.0075 0.01"/>
                        <geom name="right_finger_sledge" pos="0 0.0068 0.0022" size="0.011 0.0044 0.0019"/>
                        <geom name="right_finger_diagonal" pos="0 0.0159 0.02835" quat="0.9659258 0.2588190 0 0"
                              size="0.00875 0.0035 0.01175"/>
                        <geom name="right_pad1" class="pad" pos="0 0.0055 0.0445" size="0.0085 0.004 0.0085"/>
                        <geom name="right_pad2" class="pad" pos="0.0055 0.002 0.05" size="0.003 0.002 0.003"/>
                        <geom name="right_pad3" class="pad" pos="-0.0055 0.002 0.05" size="0.003 0.002 0.003"/>
                        <geom name="right_pad4" class="pad" pos="0.0055 0.002 0.0395" size="0.003 0.002 0.0035"/>
                        <geom name="right_pad5" class="pad" pos="-0.0055 0.002 0.0395" size="0.003 0.002 0.0035"/>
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

  <contact>
    <exclude body1="fr3_link0" body2="fr3_link1"/>
    <exclude body1="hand" body2="left_finger"/>
    <exclude body1="hand" body2="right_finger"/>
    <exclude body1="left_finger" body2="right_finger"/>
  </contact>

  <!-- The mean finger position; its actuator commands the opening of each finger. -->
  <tendon>
    <fixed name="split">
      <joint joint="finger_joint1" coef="0.5"/>
      <joint joint="finger_joint2" coef="0.5"/>
    </fixed>
  </tendon>

  <equality>
    <joint name="finger_coupling" joint1="finger_joint1" joint2="finger_joint2" solimp="0.95 0.99 0.001" solref="0.005 1"/>
  </equality>

  <actuator>
    <motor name="fr3_joint1" joint="fr3_joint1" class="fr3"/>
    <motor name="fr3_joint2" joint="fr3_joint2" class="fr3"/>
    <motor name="fr3_joint3" joint="fr3_joint3" class="fr3"/>
    <motor name="fr3_joint4" joint="fr3_joint4" class="fr3"/>
    <motor name="fr3_joint5" joint="fr3_joint5" class="wrist"/>
    <motor name="fr3_joint6" joint="fr3_joint6" class="wrist"/>
    <motor name="fr3_joint7" joint="fr3_joint7" class="wrist"/>
    <!-- Stiff PD on the opening like the authors' (kp 30000, kd 10); the tendon force is capped at
         140 N so each finger squeezes with at most 70 N, the Franka Hand's continuous grasp force. -->
    <general name="gripper" tendon="split" ctrlrange="0 0.04" forcerange="-140 140"
             gaintype="fixed" gainprm="30000" biastype="affine" biasprm="0 -30000 -10"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 0 0 -1.57079 0 1.57079 -0.7853 0.04 0.04" ctrl="0 0 0 0 0 0 0 0.04"/>
  </keyframe>
</mujoco>
