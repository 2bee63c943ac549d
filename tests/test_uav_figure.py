"""Figure 3 on a few runs (experiments/uav.py): the three properties the paper reports.

(a) EM and MaxEnt coincide without occlusion; (b) with the fixed forest MaxEnt's ILE stays
clearly above 0 while EM's goes to about 0; (c) EM's ILE falls with more trajectories
under random occlusion -- in the authors' setting (the default). Plus our setting, the CLI's
outputs (PNG, JSON layout) and reproducibility.
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from experiments import uav as fig

COUNTS = (1, 2, 30)
RUNS = 6
METHODS = ("em", "maxent", "irl_star")  # IRL* (regret): in the CLI test


@pytest.fixture(scope="module")
def ile():
    # a fixed ridge: the setting's default, l2="cv", costs 26 fits per point (the CLI test
    # below runs it)
    return fig.collect(RUNS, seed=7, counts=COUNTS, panels=fig.PANELS, workers=1, progress=False,
                       methods=METHODS, l2=0.001)


def test_layout(ile):
    assert set(ile) == {"none", "fixed", "random"}
    assert set(ile["none"]) == set(ile["fixed"]) == set(METHODS)
    assert set(ile["random"]) == {"em"}  # MaxEnt and IRL* not applicable
    for methods in ile.values():
        for a in methods.values():
            assert a.shape == (RUNS, len(COUNTS)) and np.all(a >= -1e-9)


def test_a_em_coincides_with_maxent_without_occlusion(ile):
    np.testing.assert_allclose(ile["none"]["em"], ile["none"]["maxent"], atol=1e-9)


def test_b_maxent_stays_high_em_goes_to_zero(ile):
    em, me = ile["fixed"]["em"].mean(axis=0), ile["fixed"]["maxent"].mean(axis=0)
    # the goal and penalty weights get no gradient: under the ridge they are 0, the reward is
    # the movement weight alone (ILE 30.29 where it is positive), whatever the data
    assert me[-1] > 25.0
    assert em[-1] < 0.1 * me[-1]  # EM ends near 0 on MaxEnt's scale
    assert em[-1] <= em[0]


def test_ours_setting_maxent_is_constant():
    """Our setting: MaxEnt starts at 0, the goal and penalty weights stay 0, every action
    ties (constant reward) and the ILE is the same in every run and at every count."""
    ile = fig.collect(2, seed=1, counts=(1, 20), panels=("fixed",), workers=1, progress=False,
                      setting="ours", methods=("em", "maxent"))
    me = ile["fixed"]["maxent"]
    np.testing.assert_allclose(me, me[0, 0])
    assert me[0, 0] > 100 and ile["fixed"]["em"][:, -1].max() < 0.1 * me[0, 0]


def test_c_em_improves_under_random_occlusion(ile):
    em = ile["random"]["em"].mean(axis=0)
    assert em[-1] < 0.5 * em[0]


def test_seed_reproducible_across_workers():
    opts = dict(counts=(1, 5), panels=("fixed", "random"), progress=False, methods=("em",))
    a = fig.collect(2, seed=3, workers=1, **opts)
    b = fig.collect(2, seed=3, workers=2, **opts)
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
    assert doc["setting"] == "authors" and doc["features"] == ["move", "goal", "penalty"]
    w = doc["weights"]["fixed"]["irl_star"]  # [run][count][feature]
    assert np.asarray(w).shape == (2, 2, 3)
    assert set(doc["weights"]["random"]) == {"em"}
    # the ILE stored is the ILE of the weights stored
    from irl.domains import uav

    st, mdp = uav.get_setting("authors"), uav.make_mdp(setting="authors")
    assert doc["panels"]["fixed"]["em"]["ile_per_run"][1][0] == pytest.approx(
        st.ile(mdp, doc["weights"]["fixed"]["em"][1][0])
    )
    assert set(doc["panels"]) == {"none", "fixed", "random"}
    assert set(doc["panels"]["random"]) == {"em"}
    for d in doc["panels"]["fixed"].values():
        assert d["n_trajectories"] == [1, 3] and len(d["mean"]) == len(d["std"]) == 2
    assert len(doc["p_values"]["fixed"]) == 2
    text = capsys.readouterr().out
    assert "Hidden Data EM" in text and "MaxEnt IRL" in text


def test_counts_up_to_500():
    parser = argparse.ArgumentParser()
    fig.add_arguments(parser)
    assert fig._parse_counts(parser.parse_args(["--counts", "500,2"])) == (2, 500)
    for bad in ("0,60", "501"):
        with pytest.raises((ValueError, SystemExit)):
            fig._parse_counts(parser.parse_args(["--counts", bad]))


def test_bad_arguments():
    parser = argparse.ArgumentParser()
    fig.add_arguments(parser)
    for bad in (["--panels", "fog"], ["--l2", "loo"], ["--l2", "-1"], ["--setting", "paper"]):
        with pytest.raises((ValueError, SystemExit)):
            fig.run(parser.parse_args(bad))
    assert parser.parse_args(["--l2", "cv"]).l2 == "cv"
    assert parser.parse_args([]).l2 is None  # the setting's default


def test_ridge_choices_counts_and_lower_median():
    doc = {"counts": [1, 2, 5],
           "l2_used": {"fixed": {"em": [[0.001, 10.0, 0.01], [0.001, 1.0, 0.001],
                                        [0.001, 10.0, 0.1]]}}}
    text = fig.ridge_choices(doc)
    assert "N = 2   0 / 0 / 0 / 1 / 2" in text  # grid .001, .01, .1, 1, 10
    assert "N = 5   1 / 1 / 1 / 0 / 0" in text
    # N = 1 (no cv) left out of the pool: 0.001, 0.01, 0.1, 1, 10, 10 -> lower median 0.1
    assert text.endswith("lower median of the 6 EM choices: 0.1")


def test_authors_default_is_cv_and_one_trajectory_gets_the_smallest_ridge():
    from irl.selection import L2_GRID

    assert fig.DEFAULT_L2 == {"authors": "cv", "ours": 0.001}
    res = fig.run_one(0, 0, (1, 2), ("fixed",), restarts=2, methods=("em",))
    assert res["l2"]["fixed"]["em"][0] == min(L2_GRID)  # cv needs two trajectories
    assert res["l2"]["fixed"]["em"][1] in L2_GRID


def test_p_value_of_a_difference_constant_up_to_round_off():
    """MaxEnt at one ILE in every run, EM at 0: the paired differences are constant up to
    round-off, so p is 0 exactly (no t-test on a zero variance, no precision warning)."""
    import warnings

    em = np.zeros((5, 2))
    me = np.full((5, 2), 30.29)
    me[1, 0] += 1e-14
    me[:, 1] = [1.0, 2.0, 3.0, 4.0, 6.0]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        doc = fig.summarise({"fixed": {"em": em, "maxent": me}}, (10, 20), 5, 0)
    p = doc["p_values"]["fixed"]
    assert p[0] == 0.0 and 0.0 < p[1] < 0.05
