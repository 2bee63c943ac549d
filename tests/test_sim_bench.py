"""``emirl bench sim``'s reference: a recorded sort replayed by a bare ``mj_step`` loop steps
the very same physics (same states, model edits and contacts)."""

from functools import partial

import numpy as np
import pytest

from experiments import bench_sim
from irl.domains.sorting.vocabulary import correct_action
from sim.pincher_sim import PincherSim


@pytest.fixture(scope="module")
def recorded():
    sim = PincherSim()
    return sim, bench_sim._record_sort(sim, partial(correct_action, gentle=True), 0,
                                       n_per_type=1)


def test_replay_is_the_sort_bit_for_bit(recorded):
    sim, balls = recorded
    assert len(balls) == 4
    spent, steps, paths = bench_sim._replay(balls, path=True)
    assert steps == sum(len(b.ctrl) for b in balls) and spent > 0
    for b, p in zip(balls, paths, strict=True):
        assert np.array_equal(p, np.asarray(b.qpos))
    arm, ball = np.asarray(sim.scene.arm_qpos), int(sim.scene.ball_qpos[0])
    assert bench_sim._divergence(balls, paths, arm, ball) == (0.0, 0.0)
    # the gentle grasp's torque limit is set before a ball's first step, so it is in the
    # recorded model; the jaw target before opening and the clay dents are edits between
    # steps, and without them the replay is another trajectory
    grip = sim.scene.gripper_actuator
    assert all(b.model.actuator_forcerange[grip, 1] < 0.1 * sim.config.force_default
               for b in balls)
    kinds = {what for b in balls for _, what, _ in b.edits}
    assert {"state", "geom_size"} <= kinds
    bare = bench_sim._replay(balls, edits=False, path=True)[2]
    assert bench_sim._divergence(balls, bare, arm, ball)[1] > 1e-3


def test_an_unwatched_model_edit_within_a_ball_is_refused(monkeypatch):
    sim = PincherSim()
    execute = sim.execute

    def tinted(action):  # a model field the replay does not know about, changed mid-ball
        sim.model.geom_margin[0] += 1e-4
        return execute(action)

    monkeypatch.setattr(sim, "execute", tinted)
    with pytest.raises(ValueError, match="geom_margin"):
        bench_sim._record_sort(sim, correct_action, 0, n_per_type=1)
