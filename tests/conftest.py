"""Test configuration: one BLAS thread, as the ``emirl`` CLI uses (see experiments/cli.py)."""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MUJOCO_GL", "egl")


import pytest  # noqa: E402  (after the environment is set)


@pytest.fixture(scope="module")
def human():
    """The human ball-sorting MDP."""
    from irl.domains.sorting import human_mdp

    return human_mdp()


@pytest.fixture(scope="module")
def robot():
    """The robot ball-sorting MDP with the paper's drop rates (Sec. 4.1)."""
    from irl.domains.sorting import robot_mdp

    return robot_mdp(drop={"default": 0.11, "gentle": 0.17})
