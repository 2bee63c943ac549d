"""``emirl calibrate`` (small), the calibration files, the PNG view helper."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from experiments import calibrate, calibration
from irl.domains.sorting import ROBOT_DURATIONS, Action, BallType


def test_wilson_interval():
    lo, hi = calibrate.wilson(11, 100)
    assert lo < 0.11 < hi and 0.05 < lo and hi < 0.2
    assert calibrate.wilson(0, 50)[0] == 0.0


def test_calibrate_small_run_schema():
    res = calibrate.calibrate(trials=3, seed=1, progress=False)
    assert res["trials"] == 3
    assert set(res["drop"]) == {"default", "gentle"}
    assert set(res["damage"]) == {t.name for t in BallType}
    for t in BallType:
        for g in ("default", "gentle"):
            assert 0.0 <= res["damage"][t.name][g] <= 1.0
            if not t.soft:
                assert res["damage"][t.name][g] == 0.0
    assert {Action[a] for a in res["durations"]} >= {Action.GRAB_DEFAULT, Action.MOVE_CENTER}
    assert res["durations"]["GRAB_DEFAULT"] == res["durations"]["GRAB_GENTLE"]
    assert calibrate.calibrate(trials=3, seed=1, progress=False)["drop"] == res["drop"]
    text = calibrate.format_report(res)
    assert "0.11" in text and "0.17" in text
    cal = calibration.validate(json.loads(json.dumps(res)), "fresh")  # what table1 reads
    assert cal.drop == res["drop"] and cal.durations[Action.GRAB_DEFAULT] > 0
    for t in BallType:
        for g in ("default", "gentle"):
            row = res["by_type"][t.name][g]
            assert row["trials"] == 3 and row["damage"] == res["damage"][t.name][g]
            assert row["drop"] + row["sorted"] + row["misplaced"] == pytest.approx(1.0)
            lo, hi = row["drop_ci95"]
            assert lo <= row["drop"] <= hi
    n = 3 * len(BallType)
    f = res["fisher"]["drop"]
    assert f["gentle"][1] == f["default"][1] == n and 0 <= f["p_two_sided"] <= 1
    assert set(res["fisher"]["damage"]) == {t.name for t in BallType if t.soft}
    assert "Fisher" in text


def test_fisher_exact_against_brute_force():
    # one-sided p = P(gentle count >= observed) under the hypergeometric law of the margins
    from math import comb

    k_a, n_a, k_b, n_b = 7, 20, 2, 20
    total = k_a + k_b
    p = sum(comb(n_a, k) * comb(n_b, total - k) for k in range(k_a, min(n_a, total) + 1))
    p /= comb(n_a + n_b, total)
    res = calibrate.fisher(k_a, n_a, k_b, n_b)
    assert res["p_gentle_greater"] == pytest.approx(p)
    assert res["p_two_sided"] >= res["p_gentle_greater"]


def test_shipped_calibration_loads():
    cal = calibration.resolve(None)
    assert cal.source == str(calibration.DEFAULT_PATH) and cal.label == "measured"
    data = cal.raw
    assert data["trials"] >= 100
    assert set(cal.durations) == set(Action)
    for t in BallType:
        per = data["by_type"][t.name]
        assert {per[g]["trials"] for g in ("default", "gentle")} == {data["trials"]}
        if t.soft:  # the default squeeze dents clay visibly, the gentle one does not
            assert data["damage"][t.name]["default"] > 0.9 > 0.1 > data["damage"][t.name]["gentle"]
        else:
            assert data["damage"][t.name] == {"default": 0.0, "gentle": 0.0}
    for g in ("default", "gentle"):  # the pooled drop rate is the mean over ball types
        mean = np.mean([data["by_type"][t.name][g]["drop"] for t in BallType])
        assert cal.drop[g] == pytest.approx(mean)


def test_paper_calibration():
    cal = calibration.resolve("paper")
    assert cal == calibration.paper()
    assert cal.drop == {"default": 0.11, "gentle": 0.17} and cal.durations is None
    assert cal.label == "paper" and "(paper)" in cal.describe()
    robot = calibration.robot_mdp(cal)
    assert robot.n_states == calibration.robot_mdp(calibration.resolve(None)).n_states


def test_calibration_durations_default_to_the_robot_mdp(tmp_path):
    path = tmp_path / "c.json"
    path.write_text(json.dumps({"drop": {"default": 0.1, "gentle": 0.2},
                                "durations": {"release_gentle": 1.2}}))
    cal = calibration.resolve(path)
    assert cal.source == str(path) and cal.label == "measured"
    assert cal.durations == {**ROBOT_DURATIONS, Action.RELEASE_GENTLE: 1.2}


@pytest.mark.parametrize("data, message", [
    ([], "'drop' field"),
    ({"drop": {"hard": 0.1, "soft": 0.2}}, "keys"),  # the grasp is default / gentle
    ({"drop": {"default": 0.1, "gentle": 1.0}}, "drop.gentle"),
    ({"drop": {"default": True, "gentle": 0.1}}, "drop.default"),
    ({"drop": {"default": 0.1, "gentle": 0.1}, "durations": []}, "'durations'"),
    ({"drop": {"default": 0.1, "gentle": 0.1}, "durations": {"grab_firm": 1}}, "unknown"),
    ({"drop": {"default": 0.1, "gentle": 0.1}, "durations": {"grab_default": -1}}, "bad"),
    ({"drop": {"default": 0.1, "gentle": 0.1}, "damage": {"CLAY": {}}}, "'damage'"),
    ({"drop": {"default": 0.1, "gentle": 0.1}, "damage": {"SOFT_RED": {"default": 1}}},
     "damage.SOFT_RED"),
    ({"drop": {"default": 0.1, "gentle": 0.1},
      "damage": {"SOFT_RED": {"default": 1.5, "gentle": 0}}}, "damage.SOFT_RED.default"),
    ({"drop": {"default": 0.1, "gentle": 0.1},
      "by_type": {"HARD_BLACK": {"default": {"drop": 0.1, "damage": 0, "trials": 0},
                                 "gentle": {"drop": 0.1, "damage": 0, "trials": 4}}}},
     "by_type.HARD_BLACK.default.trials"),
    ({"drop": {"default": 0.1, "gentle": 0.1},
      "by_type": {"HARD_BLACK": {"default": {"drop": -0.1}, "gentle": {}}}},
     "by_type.HARD_BLACK.default.drop"),
])
def test_bad_calibrations_are_value_errors(data, message):
    with pytest.raises(ValueError, match=message):
        calibration.validate(data, "mine.json")


def test_calibration_file_errors(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    with pytest.raises(ValueError, match="not valid JSON"):
        calibration.load(bad)
    with pytest.raises(OSError):
        calibration.resolve(tmp_path / "missing.json")


def test_render_png(tmp_path):
    # a fresh process: MuJoCo picks its GL backend at import, and EGL must be chosen first
    out = tmp_path / "scene.png"
    env = {**os.environ, "MUJOCO_GL": "egl"}
    proc = subprocess.run([sys.executable, "-m", "sim.view", "--out", str(out), "--width", "96",
                           "--height", "72"], env=env, capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    from matplotlib import image

    img = image.imread(out)
    assert img.shape[:2] == (72, 96) and np.ptp(img) > 0.1
