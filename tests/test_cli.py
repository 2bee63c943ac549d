"""The ``emirl`` command line: help, dispatch, bad-input errors, consistent options."""

import json
from pathlib import Path

import pytest

from experiments.cli import BENCHMARKS, SUBCOMMANDS, build_parser, main
from experiments.io import write_json


def test_help_lists_every_subcommand(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for name in [*SUBCOMMANDS, "bench"]:
        assert name in out


def test_bench_help_lists_targets(capsys):
    assert main(["bench", "--help"]) == 0
    out = capsys.readouterr().out
    assert all(name in out for name in BENCHMARKS)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["uav", "--runs", "0"], "--runs"),
        (["table1", "--seeds", "0"], "--seeds"),
        (["table1", "--seeds", "1", "--calibration", "/no/such/file.json"], "No such file"),
        (["tables", "--calibration", "/no/such/file.json"], "No such file"),
        (["replay", "--calibration", "/no/such/file.json"], "No such file"),
        (["tables", "--balls-per-type", "0"], "--balls-per-type"),
    ],
)
def test_bad_input_is_an_error_message_not_a_traceback(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"emirl {argv[0]}: error:" in err and message in err


def _options(command: str) -> dict:
    """``{option string: action}`` of one subcommand's parser."""
    parser = build_parser([command])
    sub = next(a for a in parser._actions if a.dest == "command").choices[command]
    return {o: a for a in sub._actions for o in a.option_strings}


LONG = ("table1", "tables", "uav", "calibrate", "replay")


@pytest.mark.parametrize("command", LONG)
def test_long_commands_share_their_option_names(command):
    options = _options(command)
    assert "--no-progress" in options
    if command in ("table1", "tables", "replay"):
        assert options["--calibration"].default is None  # the shipped file, everywhere
        # the count: --balls-per-type, or --balls in all (its own option, not a prefix)
        assert options["--balls-per-type"].default == 6
        assert options["--balls"].dest == "balls_per_type"
    else:
        assert "--balls" not in options and "--balls-per-type" not in options
    for option, action in options.items():
        default = action.default
        if option in ("--out", "--json", "--frames", "--save-demos") and default is not None:
            # default outputs go to out/, which git ignores; a string, checked like a given one
            assert isinstance(default, str) and Path(default).parts[0] == "out", (command, default)


@pytest.mark.parametrize("command", ["table1", "tables", "replay"])
def test_balls_counts_the_balls_in_all(command):
    """``--balls 20000`` is 20 000 balls (5 000 of each type), not ``--balls-per-type 20000``
    as an abbreviation would read it."""
    parser = build_parser([command])
    assert parser.parse_args([command, "--balls", "20000"]).balls_per_type == 5000
    assert parser.parse_args([command, "--balls-per-type", "3"]).balls_per_type == 3
    assert parser.parse_args([command]).balls_per_type == 6


def test_write_json_makes_the_folder(tmp_path):
    path = write_json(tmp_path / "a" / "b.json", {"x": [1, 2]})
    assert path.read_text().endswith("\n") and json.loads(path.read_text()) == {"x": [1, 2]}
    assert sorted(p.name for p in path.parent.iterdir()) == ["b.json"]  # no temporary left
