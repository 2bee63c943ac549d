"""The ``emirl`` command line: help, dispatch and bad-input errors."""

import pytest

from experiments.cli import BENCHMARKS, SUBCOMMANDS, main


def test_help_lists_every_subcommand(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for name in [*SUBCOMMANDS, "bench"]:
        assert name in out


def test_bench_help_lists_targets(capsys):
    with pytest.raises(SystemExit):
        main(["bench", "--help"])
    out = capsys.readouterr().out
    assert all(name in out for name in BENCHMARKS)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["uav", "--runs", "0"], "--runs"),
        (["table1", "--seeds", "0"], "--seeds"),
        (["table1", "--seeds", "1", "--calibration", "/no/such/file.json"], "No such file"),
    ],
)
def test_bad_input_is_an_error_message_not_a_traceback(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"emirl {argv[0]}: error:" in err and message in err
