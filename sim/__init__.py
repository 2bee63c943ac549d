"""MuJoCo simulation of the PhantomX Pincher ball-sorting task.

Modules: :mod:`sim.scene` (dm_control.mjcf scene builder), :mod:`sim.ik` (analytic IK),
:mod:`sim.pincher_sim` (primitives, state read from the physics, drops and damage),
:mod:`sim.runner` (``run_ball``: one ball), :mod:`sim.env` (``dm_env`` wrapper),
:mod:`sim.view` (PNG / viewer), :mod:`sim.recording` (rerun recorder).
"""

import os

# dm_control picks a GL backend at import; there is no display in CI or here.
os.environ.setdefault("MUJOCO_GL", "egl")
