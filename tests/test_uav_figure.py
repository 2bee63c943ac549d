"""Figure 3 on a few runs (experiments/uav.py): the three properties the paper reports.

(a) EM and MaxEnt coincide without occlusion; (b) with the fixed forest MaxEnt's ILE stays
clearly above 0 while EM's goes to about 0; (c) EM's ILE falls with more trajectories
under random occlusion. Plus the CLI's outputs (PNG, JSON layout) and reproducibility.
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from experiments import uav as fig

COUNTS = (1, 2, 30)
RUNS = 8


@pytest.fixture(scope="module")
def ile():
    return fig.collect(RUNS, seed=7, counts=COUNTS, panels=fig.PANELS, workers=1, progress=False)


def test_layout(ile):
    assert set(ile) == {"none", "fixed", "random"}
    assert set(ile["none"]) == set(ile["fixed"]) == {"em", "maxent", "irl_star"}
    assert set(ile["random"]) == {"em"}  # MaxEnt and IRL* not applicable
    for methods in ile.values():
        for a in methods.values():
            assert a.shape == (RUNS, len(COUNTS)) and np.all(a >= -1e-9)


def test_a_em_coincides_with_maxent_without_occlusion(ile):
    np.testing.assert_allclose(ile["none"]["em"], ile["none"]["maxent"], atol=1e-9)


def test_b_maxent_stays_high_em_goes_to_zero(ile):
    em, me = ile["fixed"]["em"].mean(axis=0), ile["fixed"]["maxent"].mean(axis=0)
    worst = ile["fixed"]["maxent"].max()
    assert me[-1] > 0.5 * worst > 0  # MaxEnt does not improve with data
    assert em[-1] < 0.1 * me[-1]  # EM ends near 0 on MaxEnt's scale
    assert em[-1] < em[0]
    doc = fig.summarise(ile, COUNTS, RUNS, 7)
    assert doc["p_values"]["fixed"][-1] < 1e-3


def test_c_em_improves_under_random_occlusion(ile):
    em = ile["random"]["em"].mean(axis=0)
    assert em[-1] < 0.5 * em[0]


def test_seed_reproducible_across_workers():
    a = fig.collect(2, seed=3, counts=(1, 5), panels=("fixed", "random"), workers=1, progress=False)
    b = fig.collect(2, seed=3, counts=(1, 5), panels=("fixed", "random"), workers=2, progress=False)
    for p in a:
        for m in a[p]:
            np.testing.assert_array_equal(a[p][m], b[p][m])


def test_cli_writes_png_and_json(tmp_path, capsys):
    parser = argparse.ArgumentParser()
    fig.add_arguments(parser)
    out, js = tmp_path / "f.png", tmp_path / "f.json"
    args = parser.parse_args(
        [
            "--runs",
            "2",
            "--counts",
            "1,3",
            "--workers",
            "1",
            "--out",
            str(out),
            "--json",
            str(js),
            "--no-progress",
        ]
    )
    assert fig.run(args) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    doc = json.loads(js.read_text())
    assert doc["runs"] == 2 and doc["seed"] == 0
    assert set(doc["panels"]) == {"none", "fixed", "random"}
    assert set(doc["panels"]["random"]) == {"em"}
    for d in doc["panels"]["fixed"].values():
        assert d["n_trajectories"] == [1, 3] and len(d["mean"]) == len(d["std"]) == 2
    assert len(doc["p_values"]["fixed"]) == 2
    text = capsys.readouterr().out
    assert "Hidden Data EM" in text and "MaxEnt IRL" in text


def test_bad_arguments():
    parser = argparse.ArgumentParser()
    fig.add_arguments(parser)
    with pytest.raises(ValueError, match="counts"):
        fig.run(parser.parse_args(["--counts", "0,60"]))
    with pytest.raises(ValueError, match="panels"):
        fig.run(parser.parse_args(["--panels", "fog"]))
