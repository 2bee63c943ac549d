"""``emirl replay --frames``: PNG frames of a run, rendered from the recorded qpos."""

import mujoco
import numpy as np
import pytest
from PIL import Image

from experiments.cli import main
from experiments.replay import frame_indices, parse_size, write_frames
from irl.domains.sorting import BallType, correct_action
from sim.pincher_sim import PincherSim, Trace
from sim.runner import run_ball


def test_replay_writes_png_frames(tmp_path, capsys):
    frames = tmp_path / "frames"
    frames.mkdir()
    (frames / "frame_00999.png").write_bytes(b"stale")  # left by an earlier, longer run
    (frames / "notes.txt").write_text("kept")
    assert main(["replay", "--method", "em", "--seed", "0", "--balls-per-type", "1",
                 "--restarts", "2", "--out", str(tmp_path / "run.rrd"), "--frames", str(frames),
                 "--fps", "2", "--size", "160x120", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert (tmp_path / "run.rrd").is_file()
    files = sorted(frames.glob("frame_*.png"))
    n = len(files)
    assert 8 <= n <= 200  # four balls of a few seconds each, at 2 fps
    assert [f.name for f in files] == [f"frame_{k:05d}.png" for k in range(n)]
    assert f"wrote {n} PNG frames" in out
    assert f"ffmpeg -framerate 2 -i {frames / 'frame_%05d.png'}" in out
    assert (frames / "notes.txt").read_text() == "kept"
    images = [np.asarray(Image.open(f).convert("RGB")) for f in files]
    for img in images:
        assert img.shape == (120, 160, 3)
        assert len(np.unique(img.reshape(-1, 3), axis=0)) > 20  # a scene, not a blank
    # the arm moves: frames differ from the first one
    assert sum(not np.array_equal(images[0], img) for img in images) >= n // 2


@pytest.mark.parametrize("args, message", [
    (["--fps", "0"], "fps must be a number > 0"),
    (["--fps", "-3"], "fps must be a number > 0"),
    (["--size", "640"], "size must be WIDTHxHEIGHT"),
    (["--size", "0x480"], "at least 1x1"),
])
def test_replay_rejects_bad_frame_arguments(tmp_path, capsys, args, message):
    frames = tmp_path / "frames"
    assert main(["replay", "--out", str(tmp_path / "run.rrd"), "--frames", str(frames),
                 *args]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "run.rrd").exists() and not frames.exists()  # checked before the run


def test_parse_size():
    assert parse_size("640x480") == (640, 480)
    assert parse_size("32X24") == (32, 24)
    for bad in ("640*480", "x480", "640x", "axb", "640x480x3", ""):
        with pytest.raises(ValueError, match="WIDTHxHEIGHT"):
            parse_size(bad)


def test_frame_indices_hold_the_latest_sample():
    times = np.array([0.0, 0.02, 0.04, 0.5, 0.52, 1.1])
    assert frame_indices(times, 1.0).tolist() == [0, 4]  # at 0 and 1.0 s; 1.1 is past the last
    assert frame_indices(times, 4.0).tolist() == [0, 2, 3, 4, 4]  # 0, .25, .5, .75, 1.0


def test_trace_qpos_reproduces_the_recorded_poses(tmp_path):
    sim = PincherSim()
    trace = Trace(every=10)
    run_ball(sim, BallType.SOFT_RED, correct_action, np.random.default_rng(0), trace=trace)
    a = trace.arrays()
    n = len(a["times"])
    assert a["qpos"].shape == (n, sim.model.nq)
    data = mujoco.MjData(sim.model)
    for k in (0, n // 3, 2 * n // 3, n - 1):
        data.qpos[:] = a["qpos"][k]
        mujoco.mj_forward(sim.model, data)
        # xpos is recorded after mj_step, i.e. at the start of that step: one step apart
        assert np.allclose(data.xpos, a["xpos"][k], atol=2e-3)
    with pytest.raises(ValueError, match="offscreen buffer"):
        write_frames(sim.model, a["times"], a["qpos"], tmp_path / "big", size=(4000, 3000))
    with pytest.raises(ValueError, match="fps must be"):
        write_frames(sim.model, a["times"], a["qpos"], tmp_path / "zero", fps=0)
    assert write_frames(sim.model, a["times"][:3], a["qpos"][:3], tmp_path / "few",
                        fps=50, size=(32, 24)) == 3
