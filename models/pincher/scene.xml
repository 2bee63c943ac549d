<!--
  The ball-sorting scene for viewing: the Pincher on the sorting table with one ball of each
  type (black hard, red soft, white hard, green soft) beside the pick spot.
  View: python -m mujoco.viewer --mjcf models/pincher/scene.xml   (needs a display), or
        MUJOCO_GL=egl python -m sim.view --out scene.png           (headless PNG)
  sim/scene.py builds the same scene with dm_control.mjcf and any number of balls.
-->
<mujoco model="pincher_sorting_scene">
  <include file="pincher.xml"/>
  <include file="arena.xml"/>
  <worldbody>
    <body name="ball_hard_black" pos="0.20 -0.13 0.010">
      <freejoint/>
      <geom class="ball_hard_black"/>
    </body>
    <body name="ball_soft_red" pos="0.23 -0.10 0.010">
      <freejoint/>
      <geom class="ball_soft_red"/>
    </body>
    <body name="ball_hard_white" pos="0.23 -0.06 0.010">
      <freejoint/>
      <geom class="ball_hard_white"/>
    </body>
    <body name="ball_soft_green" pos="0.20 -0.03 0.010">
      <freejoint/>
      <geom class="ball_soft_green"/>
    </body>
  </worldbody>
</mujoco>
