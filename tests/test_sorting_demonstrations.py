"""Synthetic human demonstrations, hiding the grasp, and the demonstrations file format."""

from __future__ import annotations

import numpy as np
import pytest

from irl import Trajectory
from irl.domains import sorting as so
from irl.domains.sorting import Action, BallPosition
from irl.domains.sorting import csv_format as dio


@pytest.fixture(scope="module")
def demos(human):  # ``human``: the MDP fixture of conftest.py
    return so.human_demonstrations(24, seed=5, mdp=human)


def test_human_sorts_24_balls_six_of_each(demos):
    types = [so.decode(t.states[0]).ball_type for t in demos]
    assert np.bincount(types, minlength=5)[1:].tolist() == [6, 6, 6, 6]
    for t in demos:
        bt = so.decode(t.states[0]).ball_type
        gentle = Action.GRAB_GENTLE if bt.soft else Action.GRAB_DEFAULT
        release = Action.RELEASE_GENTLE if bt.soft else Action.RELEASE_DEFAULT
        target = Action.MOVE_BIN1 if bt in (1, 2) else Action.MOVE_BIN2
        assert t.actions == (gentle, Action.MOVE_CENTER, target, release)
        last = so.decode(t.states[-1])
        assert last.ball_position in (BallPosition.BIN1, BallPosition.BIN2)
        assert not last.holding_ball


def test_demonstrations_are_seeded(human, demos):
    again = so.human_demonstrations(24, seed=5, mdp=human)
    other = so.human_demonstrations(24, seed=6, mdp=human)
    assert [t.states for t in again] == [t.states for t in demos]
    assert [t.states for t in other] != [t.states for t in demos]


def test_hidden_sets_contain_the_true_action(demos):
    hidden = so.hide_grasp(demos)
    grab = frozenset(int(a) for a in so.GRAB_ACTIONS)
    release = frozenset(int(a) for a in so.RELEASE_ACTIONS)
    n_sets = 0
    for full, seen in zip(demos, hidden, strict=True):
        assert seen.states == full.states
        for a, h in zip(full.actions, seen.actions, strict=True):
            if Action(a) in so.GRAB_ACTIONS | so.RELEASE_ACTIONS:
                assert isinstance(h, frozenset) and a in h and h in (grab, release)
                n_sets += 1
            else:
                assert h == a
    assert n_sets == 2 * len(demos)


def test_round_trip_complete_and_hidden(tmp_path, human, demos):
    for trajs in (demos, so.hide_grasp(demos)):
        path = tmp_path / "d.csv"
        dio.save(path, trajs, comment="two\nlines")
        back = dio.load(path, mdp=human)
        assert [(t.states, t.actions) for t in back] == [(t.states, t.actions) for t in trajs]


def test_round_trip_unknown_entries():
    s0 = so.encode(BallPosition.TABLE, 2, False, 0)
    unknown_tb = frozenset(so.encode(BallPosition.TABLE, 2, True, k) for k in range(12))
    traj = Trajectory(
        [s0, unknown_tb, None, so.encode(BallPosition.BIN1, 2, True, 6), 7],
        [frozenset({0, 1}), None, frozenset({3, 4}), Action.RELEASE_GENTLE],
    )
    text = dio.dumps([traj])
    assert "table,2,true,?,?" in text and "?,?,?,?,move_bin1|move_bin2" in text
    back = dio.loads(text)[0]
    assert back.states == traj.states and back.actions == traj.actions


def test_the_documented_example_loads(human):
    doc = dio.__doc__
    example = "\n".join(
        ln.strip() for ln in doc.split("Example")[1].splitlines()[2:9] if ln.strip()
    )
    (traj,) = dio.loads(example, mdp=human)
    assert traj.actions[0] == frozenset({0, 1}) and traj.actions[2] == Action.MOVE_BIN1


GOOD = """# comment
episode,step,ball_position,ball_type,holding,time_bin,action
0,0,table,2,false,0,grab
0,1,table,2,true,7,move_center
0,2,center,2,true,5,move_bin1
0,3,bin1,2,true,6,release
0,4,bin1,2,false,8,
"""


@pytest.mark.parametrize(
    ("old", "new", "line", "field"),
    [
        ("0,1,table,2,true,7,move_center", "0,1,table,2,true,7,move_centre", 4, "action"),
        ("0,2,center,2", "0,2,centre,2", 5, "ball_position"),
        ("0,3,bin1,2,true,6", "0,3,bin1,7,true,6", 6, "ball_type"),
        ("0,3,bin1,2,true,6", "0,3,bin1,2,yes,6", 6, "holding"),
        ("0,4,bin1,2,false,8,", "0,4,bin1,2,false,12,", 7, "time_bin"),
        ("0,2,center", "0,3,center", 5, "step"),
        ("0,2,center", "x,2,center", 5, "episode"),
        ("0,4,bin1,2,false,8,", "0,4,bin1,2,false,8,release", 7, "action"),
        ("0,1,table,2,true,7,move_center", "0,1,table,2,true,7,", 4, "action"),
    ],
)
def test_bad_input_names_line_and_field(old, new, line, field):
    assert old in GOOD
    with pytest.raises(ValueError, match=rf"line {line}, field '{field}'"):
        dio.loads(GOOD.replace(old, new, 1))


def test_bad_structure_errors(human):
    with pytest.raises(ValueError, match="header"):
        dio.loads(GOOD.replace("time_bin,", "bin,"))
    with pytest.raises(ValueError, match="line 4: expected 7 fields"):
        dio.loads(GOOD.replace("move_center", "move_center,extra"))
    with pytest.raises(ValueError, match="no header"):
        dio.loads("# only a comment\n")
    with pytest.raises(ValueError, match="twice"):
        dio.loads(GOOD + GOOD.splitlines()[2].replace("0,0", "1,0") + "\n1,1,table,2,true,7,\n"
                  + "\n".join(GOOD.splitlines()[2:]))  # fmt: skip


def test_checks_against_the_mdp(human):
    assert len(dio.loads(GOOD, mdp=human)) == 1
    with pytest.raises(ValueError, match="horizon"):
        dio.loads(GOOD, mdp=human.with_horizon(5))
    # moving to bin 1 cannot put the ball on the table
    bad = GOOD.replace("0,3,bin1,2,true,6,release", "0,3,table,2,true,6,release")
    with pytest.raises(ValueError, match="line 6"):
        dio.loads(bad, mdp=human)
    # grabbing in the center is not applicable
    bad = GOOD.replace("0,2,center,2,true,5,move_bin1", "0,2,center,2,true,5,grab_default")
    with pytest.raises(
        ValueError, match="line 5, field 'action': 'grab_default' is not applicable"
    ):
        dio.loads(bad, mdp=human)


def test_load_missing_file(tmp_path):
    with pytest.raises(ValueError, match="cannot read"):
        dio.load(tmp_path / "nope.csv")


# ------------------------------------------------------------------------------ hostile files
def test_a_byte_order_mark_is_read(tmp_path, human):
    path = tmp_path / "bom.csv"
    path.write_text(GOOD, encoding="utf-8-sig")
    assert path.read_bytes().startswith(b"\xef\xbb\xbf")
    (traj,) = dio.load(path, mdp=human)
    assert traj.actions[2] == Action.MOVE_BIN1
    assert len(dio.loads("\ufeff" + GOOD)) == 1


@pytest.mark.parametrize(
    ("name", "data", "hint"),
    [
        ("latin1.csv", ("# café\n" + GOOD).encode("latin-1"), "Latin-1"),
        ("utf16.csv", GOOD.encode("utf-16"), "UTF-16"),
        ("utf16le.csv", GOOD.encode("utf-16-le"), "UTF-16"),  # no BOM: NUL bytes
        ("utf32.csv", GOOD.encode("utf-32"), "UTF-32"),
        ("binary.csv", bytes(range(256)) * 4, "binary"),
        ("png.csv", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "binary"),
    ],
)
def test_a_file_that_is_not_utf8_is_named(tmp_path, name, data, hint):
    path = tmp_path / name
    path.write_bytes(data)
    with pytest.raises(ValueError) as exc:
        dio.load(path)
    message = str(exc.value)
    assert message.startswith(str(path)) and "not UTF-8 text" in message and hint in message


@pytest.mark.parametrize(
    ("header", "column"),
    [
        ("episode,step,ball_position,ball_type,holding,time_bin,action,step", "'step'"),
        ("episode,step,ball_position,ball_type,holding,time_bin,time_bin", "'time_bin'"),
        ("episode,episode,step,ball_position,ball_type,holding,time_bin,action", "'episode'"),
    ],
)
def test_a_duplicate_column_is_named(header, column):
    text = GOOD.replace(",".join(dio.COLUMNS), header)
    with pytest.raises(ValueError, match=rf"line 2: duplicate column {column}"):
        dio.loads(text)


@pytest.mark.parametrize(
    ("action", "shown"),
    [("grab_default", "'grab_default'"), ("release", "'release'"), ("?", "'?'"),
     ("move_bin1|move_bin2", "'move_bin1|move_bin2'"), ("grab_hard", "'grab_default'")],
)
def test_an_action_on_the_last_row_is_named(action, shown):
    text = GOOD.replace("0,4,bin1,2,false,8,", f"0,4,bin1,2,false,8,{action}")
    with pytest.raises(ValueError, match=r"line 7, field 'action'") as exc:
        dio.loads(text)
    assert f"(got {shown})" in str(exc.value)
    assert "(got 5)" not in str(exc.value)


def test_episodes_showing_grasp(demos):
    assert dio.episodes_showing_grasp(demos) == len(demos)
    assert dio.episodes_showing_grasp(so.hide_grasp(demos)) == 0
    hidden = dio.loads(GOOD)  # 'grab' / 'release' hide the force
    assert dio.episodes_showing_grasp(hidden) == 0
