"""Option types of the ``emirl`` commands: every value is checked when the line is parsed.

Each function here is an argparse ``type=``: it turns the text of one option into its value or
raises :class:`argparse.ArgumentTypeError`, which argparse reports as
``emirl COMMAND: error: argument --NAME: MESSAGE`` with exit status 2, before any work starts.
Output paths are checked the same way (not an existing folder, a writable place, a known
extension); their folders are created only when the file is written
(:mod:`experiments.io`). A path default is a string, so argparse runs it through the same
check.
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path

__all__ = [
    "Error",
    "add_ball_count",
    "checked",
    "choice_list",
    "distinct_outputs",
    "finite_float",
    "image_path",
    "input_file",
    "int_list",
    "integer",
    "non_negative_float",
    "non_negative_int",
    "output_dir",
    "output_file",
    "positive_float",
    "positive_int",
    "probability",
    "seed",
]

#: What every type here raises; argparse turns it into ``error: argument --NAME: MESSAGE``.
Error = argparse.ArgumentTypeError


def _named(fn: Callable, name: str, output: bool = False) -> Callable:
    fn.__name__ = fn.__qualname__ = name  # argparse names the type in some messages
    fn.is_output = output  # read by distinct_outputs
    return fn


# ------------------------------------------------------------------------------ numbers
def integer(low: int | None = None, high: int | None = None) -> Callable[[str], int]:
    """An integer in ``[low, high]`` (either bound may be None). ``"2.5"``, ``"1e3"``, ``"nan"``
    and ``""`` are refused: a count or a seed is never rounded silently."""
    if low is not None and high is not None:
        bound = f"an integer in [{low}, {high}]"
    elif low is not None:
        bound = f"an integer >= {low}"
    elif high is not None:
        bound = f"an integer <= {high}"
    else:
        bound = "an integer"

    def parse(text: str) -> int:
        try:
            value = int(str(text).strip(), 10)
        except ValueError:
            raise Error(f"must be {bound}, got {text!r}") from None
        if (low is not None and value < low) or (high is not None and value > high):
            raise Error(f"must be {bound}, got {text!r}")
        return value

    return _named(parse, bound)


#: A count of at least one (runs, seeds, trials, workers, restarts, balls, ...).
positive_int = _named(integer(1), "positive_int")
#: A count that may be 0 (e.g. ``tables --seeds 0`` skips the ILE).
non_negative_int = _named(integer(0), "non_negative_int")
#: A seed: a non-negative integer, as :class:`numpy.random.SeedSequence` takes.
seed = _named(integer(0), "seed")


def _balls_in_all(text: str) -> int:
    """``--balls N``: ``N`` balls in all, a multiple of the 4 ball types; the value is the
    number of each type (what ``--balls-per-type`` gives)."""
    n = positive_int(text)
    if n % 4:
        raise Error(f"must be a multiple of 4 (the 4 ball types in equal numbers), got {n}")
    return n // 4


def add_ball_count(parser: argparse.ArgumentParser, default: int = 6, what: str = "") -> None:
    """``--balls-per-type K`` (default ``default``) or ``--balls N`` (``N = 4 K`` in all), one
    of the two, both read as ``args.balls_per_type``: ``--balls`` is an option of its own,
    not an abbreviation of ``--balls-per-type``."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--balls-per-type", type=positive_int, default=default,
                       help=f"balls of each type{what} ({default})")  # fmt: skip
    group.add_argument("--balls", type=_named(_balls_in_all, "balls_in_all"),
                       dest="balls_per_type", metavar="N",
                       help=f"balls in all{what}, a multiple of 4 ({4 * default})")  # fmt: skip


def finite_float(
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> Callable[[str], float]:
    """A finite number in the interval from ``low`` to ``high`` (closed unless ``*_open``);
    ``nan``, ``inf`` and ``-inf`` are always refused."""
    parts = []
    if low is not None:
        parts.append(f"{'>' if low_open else '>='} {low:g}")
    if high is not None:
        parts.append(f"{'<' if high_open else '<='} {high:g}")
    bound = "a finite number" + (" " + " and ".join(parts) if parts else "")

    def parse(text: str) -> float:
        try:
            value = float(str(text).strip())
        except ValueError:
            raise Error(f"must be {bound}, got {text!r}") from None
        bad = not math.isfinite(value)
        if low is not None:
            bad |= value <= low if low_open else value < low
        if high is not None:
            bad |= value >= high if high_open else value > high
        if bad:
            raise Error(f"must be {bound}, got {text!r}")
        return value

    return _named(parse, bound)


#: A finite number >= 0 (a ridge ``--l2``, ...).
non_negative_float = _named(finite_float(0.0), "non_negative_float")
#: A finite number > 0 (a rate such as ``--fps``).
positive_float = _named(finite_float(0.0, low_open=True), "positive_float")
#: A probability in [0, 1].
probability = _named(finite_float(0.0, 1.0), "probability")


def int_list(low: int | None = None, high: int | None = None) -> Callable[[str], tuple[int, ...]]:
    """Comma-separated integers in ``[low, high]``, as a sorted tuple without repeats
    (``"5,1,2,2"`` -> ``(1, 2, 5)``); at least one."""
    item = integer(low, high)

    def parse(text: str) -> tuple[int, ...]:
        parts = [p for p in str(text).split(",") if p.strip()]
        if not parts:
            raise Error(f"must be comma-separated integers, got {text!r}")
        try:
            return tuple(sorted({item(p) for p in parts}))
        except Error as exc:
            raise Error(f"every item {exc}") from None

    return _named(parse, "int_list")


def choice_list(choices: Iterable[str]) -> Callable[[str], tuple[str, ...]]:
    """Comma-separated names out of ``choices``, in the given order without repeats; at least
    one."""
    allowed = tuple(choices)

    def parse(text: str) -> tuple[str, ...]:
        names = tuple(dict.fromkeys(p.strip() for p in str(text).split(",") if p.strip()))
        bad = [n for n in names if n not in allowed]
        if bad or not names:
            raise Error(f"must be comma-separated names out of {','.join(allowed)}, got {text!r}")
        return names

    return _named(parse, "choice_list")


def checked(fn: Callable[[str], object]) -> Callable[[str], object]:
    """``fn`` as an argparse type: its ValueError becomes the option's error message."""

    def parse(text: str):
        try:
            return fn(text)
        except ValueError as exc:
            raise Error(str(exc)) from None

    return _named(parse, getattr(fn, "__name__", "value"))


# ------------------------------------------------------------------------------ paths
def _can_write_in(folder: Path) -> None:
    """Create and remove a file in ``folder``: the one test that also holds for root, read-only
    mounts and special file systems."""
    try:
        fd, name = tempfile.mkstemp(dir=folder, prefix=".emirl-probe-")
    except OSError as exc:
        raise Error(f"cannot write in {folder} ({exc.strerror})") from None
    os.close(fd)
    os.unlink(name)


def _writable_place(path: Path) -> None:
    """The nearest existing ancestor of ``path`` is a folder we may write in."""
    parent = path.parent
    while not parent.exists():
        if parent.is_symlink():  # a dangling link: mkdir would fail
            raise Error(f"{parent} is a broken link")
        parent = parent.parent
    if not parent.is_dir():
        raise Error(f"cannot create {path}: {parent} is not a folder")
    _can_write_in(parent)


def output_file(suffixes: Iterable[str] | None = None) -> Callable[[str], Path]:
    """A file to write: not an existing folder, not a read-only file, in a place where its
    missing folders can be created; with ``suffixes`` (lower case, with the dot), ending in one
    of them."""
    allowed = tuple(sorted(s.lower() for s in suffixes)) if suffixes is not None else None

    def parse(text: str) -> Path:
        if not str(text).strip():
            raise Error("must be a file path, got ''")
        path = Path(text)
        if path.is_dir():
            raise Error(f"{path} is a folder, not a file")
        if allowed is not None and path.suffix.lower() not in allowed:
            raise Error(f"{text!r} must end in one of {', '.join(allowed)}")
        if path.exists():  # replaced by a rename: its folder must take a new file
            _can_write_in(path.parent)
        else:
            _writable_place(path)
        return path

    return _named(parse, "output_file", output=True)


def distinct_outputs(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """``parser.error`` (exit status 2) when two output options of one command name the same
    path, e.g. ``uav --out x.png --json x.png``: one would overwrite the other."""
    seen: dict[Path, str] = {}
    for action in parser._actions:
        value = getattr(args, action.dest, None)
        if value is None or not getattr(action.type, "is_output", False):
            continue
        key = Path(value).resolve()
        if key in seen:
            parser.error(f"argument {action.option_strings[0]}: {value} is also the path of "
                         f"{seen[key]}")
        seen[key] = action.option_strings[0]


def output_dir(text: str) -> Path:
    """A folder to write files in: an existing writable folder, or one that can be created."""
    if not str(text).strip():
        raise Error("must be a folder path, got ''")
    path = Path(text)
    if path.exists():
        if not path.is_dir():
            raise Error(f"{path} exists and is not a folder")
        _can_write_in(path)
    else:
        _writable_place(path)
    return path


output_dir.is_output = True


def image_path(text: str) -> Path:
    """An image file for ``matplotlib``'s ``savefig``: its extension names one of the formats
    matplotlib writes (png, pdf, svg, ...)."""
    from matplotlib.backend_bases import FigureCanvasBase

    formats = {"." + f for f in FigureCanvasBase.get_supported_filetypes()}
    return output_file(formats)(text)


image_path.is_output = True


def input_file(text: str) -> Path:
    """An existing, readable file."""
    path = Path(text)
    if not path.exists():
        raise Error(f"{path}: no such file")
    if path.is_dir():
        raise Error(f"{path} is a folder, not a file")
    if not os.access(path, os.R_OK):
        raise Error(f"cannot read {path} (permission denied)")
    return path
