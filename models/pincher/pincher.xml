<!--
  PhantomX Pincher (Trossen Robotics), 4-DOF arm + parallel gripper, written from published
  dimensions (turtlebot_arm URDF/xacro and phantomx_pincher, BSD-3-Clause; ROBOTIS AX-12A
  e-manual). Primitive geoms only. Frames: base on the table top at its origin, +x forward,
  +z up; at q = 0 the arm points straight up. See README.md for the source of every number.
-->
<mujoco model="phantomx_pincher">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10">
    <flag sleep="enable"/>
  </option>

  <default>
    <default class="pincher">
      <!-- AX-12A: geared 254:1, reflected rotor inertia ~5e-3 kg m^2, light viscous loss -->
      <joint damping="0.05" armature="0.005" frictionloss="0.005"/>
      <!-- AX-12A stall torque 1.5 N m (12 V); position servo, no velocity limit in MuJoCo -->
      <position kp="50" kv="1.2" forcerange="-1.5 1.5"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
        <default class="servo">
          <geom type="box" size="0.016 0.020 0.025" material="servo"/>
        </default>
        <default class="bracket">
          <geom material="bracket"/>
        </default>
      </default>
      <default class="collision">
        <!-- links touch only the world (table, bins): contype 2 pairs with the world's
             conaffinity 3, never with balls or each other -->
        <geom group="3" contype="2" conaffinity="0" density="0"/>
        <default class="finger_pad">
          <!-- condim 4 (torsional friction), solref 0.004 1 (stiff, critically damped); the
               ball's own friction wins (MuJoCo takes the max), so the pad's is low -->
          <geom type="box" size="0.004 0.0015 0.007" contype="1" conaffinity="1" condim="4"
                friction="0.1 0.005 0.0001" solref="0.004 1" material="pad" group="3"/>
        </default>
      </default>
      <default class="finger">
        <joint type="slide" axis="0 1 0" range="0.001 0.0155" damping="0.5" armature="0.002"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="servo" rgba="0.12 0.12 0.12 1"/>
    <material name="bracket" rgba="0.75 0.75 0.78 1"/>
    <material name="pad" rgba="0.25 0.25 0.3 1"/>
    <material name="base" rgba="0.2 0.2 0.22 1"/>
  </asset>

  <worldbody>
    <body name="base" childclass="pincher">
      <inertial pos="0 0 0.03" mass="0.15" diaginertia="2e-4 2e-4 2e-4"/>
      <geom class="visual" type="box" size="0.05 0.05 0.004" pos="0 0 0.004" material="base"/>
      <geom class="servo" pos="0 0 0.06"/>
      <geom class="collision" type="box" size="0.05 0.05 0.0405" pos="0 0 0.0405"/>
      <body name="pan_link" pos="0 0 0.1">
        <inertial pos="0 0 0.025" mass="0.07" diaginertia="3e-5 3e-5 2e-5"/>
        <joint name="pan" axis="0 0 1" range="-2.617 2.617"/>
        <geom class="bracket" type="box" size="0.02 0.025 0.004" pos="0 0 0.004"/>
        <geom class="servo" pos="0 0 0.025" size="0.02 0.016 0.02"/>
        <body name="shoulder_link" pos="0 0 0.04">
          <inertial pos="0 0 0.06" mass="0.075" diaginertia="8e-5 8e-5 1.5e-5"/>
          <joint name="shoulder" axis="0 1 0" range="-2.2 2.16"/>
          <geom class="bracket" type="box" size="0.012 0.022 0.04" pos="0 0 0.045"/>
          <geom class="servo" pos="0 0 0.105" size="0.02 0.016 0.02"/>
          <geom class="collision" type="capsule" size="0.018" fromto="0 0 0.02 0 0 0.085"/>
          <body name="elbow_link" pos="0 0 0.105">
            <inertial pos="0 0 0.06" mass="0.075" diaginertia="8e-5 8e-5 1.5e-5"/>
            <joint name="elbow" axis="0 1 0" range="-2.42 2.38"/>
            <geom class="bracket" type="box" size="0.012 0.022 0.04" pos="0 0 0.045"/>
            <geom class="servo" pos="0 0 0.105" size="0.02 0.016 0.02"/>
            <geom class="collision" type="capsule" size="0.018" fromto="0 0 0.02 0 0 0.085"/>
            <body name="wrist_link" pos="0 0 0.105">
              <inertial pos="0 0 0.04" mass="0.08" diaginertia="5e-5 5e-5 1.5e-5"/>
              <joint name="wrist" axis="0 1 0" range="-1.72 1.68"/>
              <geom class="bracket" type="box" size="0.012 0.022 0.015" pos="0 0 0.015"/>
              <geom class="servo" pos="0 0 0.045" size="0.02 0.016 0.012"/>
              <geom class="bracket" type="box" size="0.01 0.022 0.003" pos="0 0 0.063"/>
              <geom class="collision" type="box" size="0.02 0.02 0.02" pos="0 0 0.04"/>
              <site name="tool" pos="0 0 0.085" size="0.003" rgba="1 0.5 0 1" group="4"/>
              <body name="finger_left" pos="0 0 0.085">
                <inertial pos="0 0.004 -0.008" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/>
                <joint name="finger_left" class="finger"/>
                <geom class="bracket" type="box" size="0.006 0.001 0.012" pos="0 0.004 -0.01"/>
                <geom name="pad_left" class="finger_pad" pos="0 0.0015 0"/>
              </body>
              <body name="finger_right" pos="0 0 0.085">
                <inertial pos="0 -0.004 -0.008" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/>
                <joint name="finger_right" class="finger" axis="0 -1 0"/>
                <geom class="bracket" type="box" size="0.006 0.001 0.012" pos="0 -0.004 -0.01"/>
                <geom name="pad_right" class="finger_pad" pos="0 -0.0015 0"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- gripper opening (m) = sum of the two half-openings; the tendon force is the squeeze
         of each finger (N) -->
    <fixed name="opening">
      <joint joint="finger_left" coef="1"/>
      <joint joint="finger_right" coef="1"/>
    </fixed>
  </tendon>

  <equality>
    <joint joint1="finger_right" joint2="finger_left" polycoef="0 1 0 0 0" solref="0.004 1"/>
  </equality>

  <actuator>
    <position class="pincher" name="pan" joint="pan" ctrlrange="-2.617 2.617"/>
    <position class="pincher" name="shoulder" joint="shoulder" ctrlrange="-2.2 2.16"/>
    <position class="pincher" name="elbow" joint="elbow" ctrlrange="-2.42 2.38"/>
    <position class="pincher" name="wrist" joint="wrist" ctrlrange="-1.72 1.68"/>
    <!-- gripper servo driving the jaws: per-finger squeeze limited by the servo torque limit
         (default 1.0 N; the gentle grasp lowers it at run time, see sim/pincher_sim.py) -->
    <position name="gripper" tendon="opening" kp="200" kv="3" ctrlrange="0.002 0.031"
              forcerange="-1.0 1.0"/>
  </actuator>

  <keyframe>
    <!-- home: tool 6 cm above the table pick spot, gripper open -->
    <key name="home" qpos="-0.5236 0.9474 0.6553 1.5389 0.0155 0.0155"
         ctrl="-0.5236 0.9474 0.6553 1.5389 0.031"/>
  </keyframe>
</mujoco>
