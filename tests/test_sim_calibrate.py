"""``emirl calibrate`` (small), the shipped calibration file, the PNG view helper."""

import json
import os
import subprocess
import sys

import numpy as np

from experiments import calibrate
from irl.domains.sorting import Action, BallType


def test_wilson_interval():
    lo, hi = calibrate.wilson(11, 100)
    assert lo < 0.11 < hi and 0.05 < lo and hi < 0.2
    assert calibrate.wilson(0, 50)[0] == 0.0


def test_calibrate_small_run_schema():
    res = calibrate.calibrate(trials=3, seed=1, progress=False)
    assert res["trials"] == 3
    assert set(res["drop"]) == {"hard", "soft"}
    assert set(res["damage"]) == {t.name for t in BallType}
    for t in BallType:
        for g in ("hard", "soft"):
            assert 0.0 <= res["damage"][t.name][g] <= 1.0
            if not t.soft:
                assert res["damage"][t.name][g] == 0.0
    assert {Action[a] for a in res["durations"]} >= {Action.GRAB_HARD, Action.MOVE_CENTER}
    assert res["durations"]["GRAB_HARD"] == res["durations"]["GRAB_SOFT"]
    assert calibrate.calibrate(trials=3, seed=1, progress=False)["drop"] == res["drop"]
    text = calibrate.format_report(res)
    assert "0.11" in text and "0.17" in text


def test_shipped_calibration_loads():
    data = json.loads((calibrate.DEFAULT_JSON).read_text())
    assert data["trials"] >= 100
    assert 0 < data["drop"]["hard"] < data["drop"]["soft"] < 0.5  # gentle slips more
    for t in BallType:
        if t.soft:
            assert data["damage"][t.name]["hard"] > 0.9 > 0.1 > data["damage"][t.name]["soft"]
        else:
            assert data["damage"][t.name] == {"hard": 0.0, "soft": 0.0}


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
