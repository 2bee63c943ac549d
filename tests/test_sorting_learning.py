"""Tables 2-3 properties: what each learner makes of a 24-ball demonstration."""

from __future__ import annotations

import json

import numpy as np
import pytest

from experiments import methods, tables
from irl import ile
from irl.domains import sorting as so

SEEDS = (0, 1, 2)


@pytest.fixture(scope="module", params=SEEDS)
def learned(request, human):
    demos = so.human_demonstrations(24, seed=request.param, mdp=human)
    return methods.learn(demos, request.param, mdp=human, methods=("maxent", "em", "control"))


def test_em_and_control_sort_by_colour_and_handle_soft_gently(learned, robot):
    for m in ("em", "control"):
        table = so.policy_table(robot, learned[m].weights)
        for bt, row in table.items():
            assert row["bin"] == (1 if bt in (1, 2) else 2), (m, bt)
            assert row["gentle"] == bt.soft, (m, bt)


def test_maxent_handles_everything_firmly(learned, robot):
    w = learned["maxent"].weights
    assert np.all(w[8:] == 0.0)  # no gradient reaches the gentle features
    table = so.policy_table(robot, w)
    assert not any(row["gentle"] for row in table.values())
    assert [row["bin"] for row in table.values()] == [1, 1, 2, 2]


def test_em_recovers_the_true_policy_maxent_does_not(learned, human):
    assert ile(human, so.TRUE_WEIGHTS, learned["em"].weights) == pytest.approx(0.0, abs=1e-9)
    assert ile(human, so.TRUE_WEIGHTS, learned["control"].weights) == pytest.approx(0.0, abs=1e-9)
    assert ile(human, so.TRUE_WEIGHTS, learned["maxent"].weights) > 1.0


def test_em_weights_sign_like_the_control(learned):
    em, ctrl = learned["em"].weights, learned["control"].weights
    assert np.array_equal(np.sign(em[8:]), np.sign(ctrl[8:]))
    assert np.sign(em[9]) > 0 and np.sign(em[8]) < 0


def test_learn_rewards_with_hidden_demonstrations_skips_the_control(human):
    hidden = so.hide_grasp(so.human_demonstrations(8, seed=0, mdp=human))
    out = methods.learn_rewards(hidden, seed=0, mdp=human, methods=("maxent", "em"), restarts=2)
    assert set(out) == {"maxent", "em"} and all(w.shape == (12,) for w in out.values())
    with pytest.raises(ValueError, match="control"):
        methods.learn(hidden, mdp=human, methods=("control",))
    with pytest.raises(ValueError, match="unknown"):
        methods.learn(hidden, mdp=human, methods=("bogus",))


def _run_tables(tmp_path, name, *extra):
    import argparse

    parser = argparse.ArgumentParser()
    tables.add_arguments(parser)
    path = tmp_path / name
    args = parser.parse_args(["--seeds", "2", "--restarts", "3", "--json", str(path), *extra])
    assert tables.run(args) == 0
    return json.loads(path.read_text())


def test_tables_cli_json_is_complete_and_deterministic(tmp_path, capsys):
    a = _run_tables(tmp_path, "a.json")
    out = capsys.readouterr().out
    assert "Table 2" in out and "Table 3" in out and "ILE" in out and "paper" in out
    b = _run_tables(tmp_path, "b.json")
    assert a == b
    assert set(a["weights"]) == set(methods.METHODS)
    assert all(len(w) == 12 for w in a["weights"].values())
    for m in methods.METHODS:
        assert set(a["policy"][m]) == {"1", "2", "3", "4"}
        assert {"bin", "gentle"} <= set(a["policy"][m]["1"])
        assert {"mean", "std"} <= set(a["ile"][m])
    assert a["policy"]["em"]["2"] == {**a["policy"]["em"]["2"], "bin": 1, "gentle": True}


def test_tables_cli_learns_from_a_user_file(tmp_path, human):
    from irl.domains.sorting import csv_format as dio

    path = tmp_path / "mine.csv"
    dio.save(path, so.hide_grasp(so.human_demonstrations(24, seed=9, mdp=human)))
    out = _run_tables(tmp_path, "c.json", "--demos", str(path))
    assert set(out["weights"]) == {"maxent", "irl_star", "em"} and out["ile"] == {}
