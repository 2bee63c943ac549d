<!--
  The sorting table for the Pincher (no robot, no balls): table top at z = 0 with the robot
  base at the origin, a pick spot, a centre pad, bin 1 and bin 2, light and floor.
  sim/scene.py attaches pincher.xml at the origin and adds balls; scene.xml includes both.
-->
<mujoco model="sorting_arena">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10">
    <flag sleep="enable"/>
  </option>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="-130" elevation="-35" offwidth="1280" offheight="960"/>
    <quality shadowsize="2048"/>
  </visual>

  <default>
    <default class="world">
      <!-- table, centre pad and bins: touched by the balls and by every link of the arm
           (contype/conaffinity bit 1; pincher.xml's collision geoms use the same bit) -->
      <geom contype="1" conaffinity="1" condim="3" friction="0.6 0.005 0.0001"
            solref="0.004 1"/>
      <default class="wall">
        <geom type="box" material="bin"/>
      </default>
      <default class="marker">
        <geom type="cylinder" contype="0" conaffinity="0" group="1"/>
      </default>
    </default>
    <!-- balls, 20 mm diameter (the gripper opens to 31 mm). Hard: stiff contact; soft clay:
         softer solimp (more penetration at the same force, no extra slip, see README).
         One class per ball type, ball_<type>, the one home of its radius, mass and colour;
         sim/scene.py reads them from here. -->
    <default class="ball">
      <geom type="sphere" size="0.010" condim="4" friction="0.7 0.005 0.0001" solref="0.004 1"
            contype="1" conaffinity="1"/>
      <default class="ball_hard">
        <!-- solid plastic ball, ~5 g -->
        <geom solimp="0.9 0.95 0.001 0.5 2" mass="0.005"/>
        <default class="ball_hard_black">
          <geom material="black"/>
        </default>
        <default class="ball_hard_white">
          <geom material="white"/>
        </default>
      </default>
      <default class="ball_soft">
        <!-- plasticine, ~1.8 g/cm^3 -> 7.5 g; elasto-plastic (sim/clay.py): the permanent dent
             is the shape, so its remaining elastic contact is as stiff as a hard ball's -->
        <geom solimp="0.9 0.95 0.001 0.5 2" mass="0.0075"/>
        <default class="ball_soft_red">
          <geom material="red"/>
        </default>
        <default class="ball_soft_green">
          <geom material="green"/>
        </default>
      </default>
    </default>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.25 0.27 0.3" rgb2="0.2 0.22 0.25"
             width="256" height="256" mark="edge" markrgb="0.3 0.32 0.35"/>
    <material name="floor" texture="grid" texrepeat="8 8" reflectance="0.1"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.5 0.6 0.7" rgb2="0.1 0.1 0.15"
             width="256" height="256"/>
    <material name="table" rgba="0.62 0.5 0.36 1"/>
    <material name="bin" rgba="0.2 0.4 0.8 1"/>
    <material name="bin2" rgba="0.85 0.55 0.15 1"/>
    <material name="center" rgba="0.45 0.45 0.45 1"/>
    <material name="spot" rgba="0.9 0.9 0.2 1"/>
    <material name="black" rgba="0.05 0.05 0.05 1"/>
    <material name="red" rgba="0.85 0.1 0.1 1"/>
    <material name="white" rgba="0.95 0.95 0.95 1"/>
    <material name="green" rgba="0.1 0.7 0.2 1"/>
  </asset>

  <worldbody>
    <light name="top" pos="0.1 0 1.0" dir="0 0 -1" diffuse="0.7 0.7 0.7" castshadow="true"/>
    <geom name="floor" type="plane" size="2 2 0.05" pos="0 0 -0.7" material="floor"
          class="world"/>
    <geom name="table" type="box" size="0.35 0.35 0.01" pos="0.05 0 -0.01" material="table"
          class="world"/>
    <!-- pick spot at r = 0.16 m, yaw -30 deg -->
    <site name="pick" pos="0.138564 -0.08 0" size="0.014 0.0005" type="cylinder" material="spot"
          group="1"/>
    <!-- centre pad at r = 0.15 m, yaw +20 deg -->
    <body name="center" pos="0.140954 0.051303 0">
      <geom name="center_pad" type="cylinder" size="0.02 0.001" pos="0 0 0.001" material="center"
            class="world"/>
    </body>
    <!-- bins: inner 70 x 70 mm, walls 30 mm; bin 1 at r = 0.17 m, yaw +70 deg; bin 2 at
         r = 0.17 m, yaw +115 deg -->
    <body name="bin1" pos="0.058143 0.159748 0" euler="0 0 1.22173">
      <geom name="bin1_floor" class="wall" size="0.038 0.038 0.0015" pos="0 0 0.0015"/>
      <geom class="wall" size="0.0015 0.038 0.015" pos="0.0365 0 0.015"/>
      <geom class="wall" size="0.0015 0.038 0.015" pos="-0.0365 0 0.015"/>
      <geom class="wall" size="0.035 0.0015 0.015" pos="0 0.0365 0.015"/>
      <geom class="wall" size="0.035 0.0015 0.015" pos="0 -0.0365 0.015"/>
    </body>
    <body name="bin2" pos="-0.071845 0.154072 0" euler="0 0 2.007129">
      <geom name="bin2_floor" class="wall" size="0.038 0.038 0.0015" pos="0 0 0.0015"
            material="bin2"/>
      <geom class="wall" size="0.0015 0.038 0.015" pos="0.0365 0 0.015" material="bin2"/>
      <geom class="wall" size="0.0015 0.038 0.015" pos="-0.0365 0 0.015" material="bin2"/>
      <geom class="wall" size="0.035 0.0015 0.015" pos="0 0.0365 0.015" material="bin2"/>
      <geom class="wall" size="0.035 0.0015 0.015" pos="0 -0.0365 0.015" material="bin2"/>
    </body>
  </worldbody>
</mujoco>
