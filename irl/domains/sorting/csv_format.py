"""Ball-sorting demonstrations on disk: a small CSV format with hidden entries.

Format (version 1)
------------------
A UTF-8 CSV file (a byte-order mark is allowed). Lines starting with ``#`` are comments
(anywhere). The first other line is the header, which must name exactly these columns, each
once (in any order)::

    episode,step,ball_position,ball_type,holding,time_bin,action

Then one row per *state* of each episode (one episode = one ball), ``H + 1`` rows for an
episode of ``H`` actions. The rows of an episode are contiguous, ``step`` counts
``0, 1, ..., H``, and the action on a row is the one taken *in* that row's state, so the
last row of an episode has an empty ``action``.

=============== ==========================================================================
column          values
=============== ==========================================================================
episode         a non-negative integer naming the episode (any id, unique per episode)
step            0, 1, ... within the episode
ball_position   ``table``, ``center``, ``bin1``, ``bin2``, ``dropped`` or ``?``
ball_type       1 (hard black), 2 (soft red), 3 (hard white), 4 (soft green) or ``?``
holding         ``true``/``false`` (also ``1``/``0``) or ``?``
time_bin        0..11, the bin of the previous action's duration (see
                :func:`irl.domains.sorting.time_bin`; 0 on the first row) or ``?``
action          ``grab_default``, ``grab_gentle``, ``move_center``, ``move_bin1``, ``move_bin2``,
                ``release_default``, ``release_gentle``; ``grab`` / ``release`` when the force
                is hidden (either one); ``a|b|...`` for "one of these"; ``?`` unknown;
                empty on the last row of an episode only (the older names
                ``grab_hard``, ``grab_soft``, ``release_hard``, ``release_soft`` are read
                as ``grab_default``, ``grab_gentle``, ``release_default``,
                ``release_gentle``)
=============== ==========================================================================

A ``?`` in a state column means that factor was not observed: the state becomes the set
of states consistent with the others. Example (one ball, the grasp hidden)::

    # emirl sorting demonstrations, format 1
    episode,step,ball_position,ball_type,holding,time_bin,action
    0,0,table,2,false,0,grab
    0,1,table,2,true,7,move_center
    0,2,center,2,true,5,move_bin1
    0,3,bin1,2,true,6,release
    0,4,bin1,2,false,8,

:func:`load` raises ``ValueError("PATH, line N, field 'F': ...")`` on bad input.
"""

from __future__ import annotations

import codecs
import csv
import io
import itertools
from pathlib import Path
from typing import NamedTuple

import numpy as np
import scipy.sparse

from irl import Trajectory

from .encoding import N_STATES, decode, encode
from .vocabulary import (
    GRAB_ACTIONS,
    N_TIME_BINS,
    RELEASE_ACTIONS,
    Action,
    BallPosition,
    BallType,
)

FORMAT_LINE = "# emirl sorting demonstrations, format 1"
COLUMNS = ("episode", "step", "ball_position", "ball_type", "holding", "time_bin", "action")

_POSITION_NAMES = {p: p.name.lower() for p in BallPosition}
_POSITION_BY_NAME = {v: k for k, v in _POSITION_NAMES.items()}
_ACTION_NAMES = {a: a.name.lower() for a in Action}
_ACTION_BY_NAME = {v: k for k, v in _ACTION_NAMES.items()}
#: Names of format 1 files written before the grasp was named default/gentle (read only).
_LEGACY_ACTION_NAMES = {
    "grab_hard": Action.GRAB_DEFAULT,
    "grab_soft": Action.GRAB_GENTLE,
    "release_hard": Action.RELEASE_DEFAULT,
    "release_soft": Action.RELEASE_GENTLE,
}
_ACTION_ALIASES = {"grab": GRAB_ACTIONS, "release": RELEASE_ACTIONS}


# ----------------------------------------------------------------------------- writing
def _factor_sets(entry) -> tuple[list, ...]:
    """Per-factor value lists of a state entry (int, None or a product set of states)."""
    if entry is None:
        return (list(BallPosition), list(BallType), [False, True], list(range(N_TIME_BINS)))
    members = [entry] if isinstance(entry, int) else sorted(entry)
    decoded = [decode(s) for s in members]
    sets = tuple(sorted({d[i] for d in decoded}) for i in range(4))
    full = (len(BallPosition), len(BallType), 2, N_TIME_BINS)
    if any(1 < len(v) < n for v, n in zip(sets, full, strict=True)) or len(members) != int(
        np.prod([len(v) for v in sets])
    ):
        raise ValueError(
            "a state set can be written only if each factor is either known or entirely "
            "unknown ('?')"
        )
    return sets


def _state_fields(entry) -> list[str]:
    pos, typ, hold, tb = _factor_sets(entry)
    return [
        _POSITION_NAMES[pos[0]] if len(pos) == 1 else "?",
        str(int(typ[0])) if len(typ) == 1 else "?",
        ("true" if hold[0] else "false") if len(hold) == 1 else "?",
        str(tb[0]) if len(tb) == 1 else "?",
    ]


def _action_field(entry) -> str:
    if entry is None:
        return "?"
    if isinstance(entry, int):
        return _ACTION_NAMES[Action(entry)]
    for alias, group in _ACTION_ALIASES.items():
        if entry == group:
            return alias
    return "|".join(_ACTION_NAMES[Action(a)] for a in sorted(entry))


def dumps(trajectories, comment: str | None = None) -> str:
    """The CSV text of ``trajectories`` (see the module docstring)."""
    buf = io.StringIO()
    buf.write(FORMAT_LINE + "\n")
    if comment:
        for line in str(comment).splitlines():
            buf.write(f"# {line}\n")
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(COLUMNS)
    for e, traj in enumerate(trajectories):
        if not isinstance(traj, Trajectory) or traj.soft:
            raise ValueError(f"trajectory {e} must be a Trajectory of ints, sets or None")
        for t, s in enumerate(traj.states):
            try:
                fields = _state_fields(s)
                act = _action_field(traj.actions[t]) if t < len(traj.actions) else ""
            except ValueError as exc:
                raise ValueError(f"trajectory {e}, step {t}: {exc}") from None
            writer.writerow([e, t, *fields, act])
    return buf.getvalue()


def save(path, trajectories, comment: str | None = None) -> None:
    """Write ``trajectories`` (sorting-MDP state and action indices) to ``path``."""
    Path(path).write_text(dumps(trajectories, comment), encoding="utf-8")


# ----------------------------------------------------------------------------- reading
class _Row(NamedTuple):
    line: int
    episode: int
    step: int
    state: object  # int, frozenset or None
    action: object  # int, frozenset, None, or "" on an episode's last row


def _parse_int(text: str, low: int, high: int | None):
    try:
        value = int(text)
    except ValueError:
        raise ValueError(f"expected an integer, got {text!r}") from None
    if value < low or (high is not None and value > high):
        bound = f"[{low}, {high}]" if high is not None else f">= {low}"
        raise ValueError(f"{value} is out of range {bound}")
    return value


def _parse_state(fields: dict[str, str]):
    def options(name, parse, everything):
        text = fields[name].strip().lower()
        if text == "?":
            return everything
        try:
            return [parse(text)]
        except ValueError as exc:
            raise _FieldError(name, str(exc)) from None

    def position(text):
        if text not in _POSITION_BY_NAME:
            raise ValueError(
                f"unknown position {text!r} (expected one of {sorted(_POSITION_BY_NAME)} or ?)"
            )
        return _POSITION_BY_NAME[text]

    def holding(text):
        if text in ("true", "1"):
            return True
        if text in ("false", "0"):
            return False
        raise ValueError(f"expected true/false, got {text!r}")

    pos = options("ball_position", position, list(BallPosition))
    typ = options("ball_type", lambda x: _parse_int(x, 1, 4), [1, 2, 3, 4])
    hold = options("holding", holding, [False, True])
    tb = options("time_bin", lambda x: _parse_int(x, 0, N_TIME_BINS - 1), range(N_TIME_BINS))
    states = [encode(*f) for f in itertools.product(pos, typ, hold, tb)]
    if len(states) == 1:
        return states[0]
    return None if len(states) == N_STATES else frozenset(states)


def _parse_action(text: str):
    text = text.strip().lower()
    if text == "":
        return ""
    if text == "?":
        return None
    members: set[int] = set()
    for part in text.split("|"):
        part = part.strip()
        if part in _ACTION_ALIASES:
            members.update(int(a) for a in _ACTION_ALIASES[part])
        elif part in _ACTION_BY_NAME:
            members.add(int(_ACTION_BY_NAME[part]))
        elif part in _LEGACY_ACTION_NAMES:
            members.add(int(_LEGACY_ACTION_NAMES[part]))
        else:
            names = sorted(_ACTION_BY_NAME) + sorted(_ACTION_ALIASES) + ["?"]
            raise ValueError(f"unknown action {part!r} (expected one of {names})")
    return members.pop() if len(members) == 1 else frozenset(members)


class _FieldError(ValueError):
    def __init__(self, field: str, message: str):
        super().__init__(message)
        self.field = field


def loads(text: str, source: str = "<string>", mdp=None) -> list[Trajectory]:
    """Parse CSV text (see the module docstring); ``source`` names it in errors.

    With ``mdp``, also check that every episode has ``mdp.horizon`` actions, that each
    observed action is applicable in its observed state and that each observed transition
    has positive probability.
    """

    def fail(line: int, field: str | None, message: str):
        where = f"{source}, line {line}" + (f", field '{field}'" if field else "")
        raise ValueError(f"{where}: {message}")

    lines = text.removeprefix("\ufeff").splitlines()  # a UTF-8 byte-order mark
    if "\x00" in text:
        fail(1 + text[: text.index("\x00")].count("\n"), None,
             "not UTF-8 text (it holds NUL bytes: UTF-16 or a binary file?)")
    content = [(i + 1, ln) for i, ln in enumerate(lines) if ln.strip() and not ln.startswith("#")]
    if not content:
        fail(len(lines) or 1, None, "no header line (expected " + ",".join(COLUMNS) + ")")
    header_line, header_text = content[0]
    header = [h.strip() for h in next(csv.reader([header_text]))]
    twice = sorted({h for h in header if header.count(h) > 1})
    if twice:
        fail(header_line, None, "duplicate column " + ", ".join(repr(h) for h in twice))
    if sorted(header) != sorted(COLUMNS):
        missing = sorted(set(COLUMNS) - set(header))
        extra = sorted(set(header) - set(COLUMNS))
        fail(
            header_line,
            None,
            f"header must name the columns {','.join(COLUMNS)} "
            f"(missing {missing}, unexpected {extra})",
        )

    rows: list[_Row] = []
    for line_no, line in content[1:]:
        values = next(csv.reader([line]))
        if len(values) != len(header):
            fail(line_no, None, f"expected {len(header)} fields, got {len(values)}")
        fields = dict(zip(header, values, strict=True))
        episode = _parse_counter(fields, "episode", line_no, fail)
        step = _parse_counter(fields, "step", line_no, fail)
        try:
            state = _parse_state(fields)
        except _FieldError as exc:
            fail(line_no, exc.field, str(exc))
        try:
            action = _parse_action(fields["action"])
        except ValueError as exc:
            fail(line_no, "action", str(exc))
        rows.append(_Row(line_no, episode, step, state, action))
    if not rows:
        fail(header_line, None, "no data rows after the header")

    episodes: list[list[_Row]] = []
    seen: set[int] = set()
    for row in rows:
        if episodes and episodes[-1][0].episode == row.episode:
            prev = episodes[-1][-1]
            if row.step != prev.step + 1:
                fail(row.line, "step", f"expected step {prev.step + 1}, got {row.step}")
            if prev.action == "":
                fail(prev.line, "action", "empty action before the end of the episode")
            episodes[-1].append(row)
            continue
        if row.episode in seen:
            fail(row.line, "episode", f"episode {row.episode} appears twice (rows not contiguous)")
        if episodes:
            _close_episode(episodes[-1], fail)
        if row.step != 0:
            fail(row.line, "step", f"an episode starts at step 0, got {row.step}")
        seen.add(row.episode)
        episodes.append([row])
    _close_episode(episodes[-1], fail)

    trajectories = [
        Trajectory([r.state for r in ep], [r.action for r in ep[:-1]]) for ep in episodes
    ]
    if mdp is not None:
        _check_against(mdp, episodes, fail)
    return trajectories


def _parse_counter(fields: dict[str, str], name: str, line: int, fail) -> int:
    try:
        return _parse_int(fields[name].strip(), 0, None)
    except ValueError as exc:
        fail(line, name, str(exc))


def _close_episode(episode: list[_Row], fail) -> None:
    last = episode[-1]
    if len(episode) < 2:
        fail(last.line, "step", f"episode {last.episode} has a single row (no action)")
    if last.action != "":
        fail(
            last.line,
            "action",
            f"the last row of episode {last.episode} must have an empty action "
            f"(got {_action_field(last.action)!r}); is a row missing?",
        )


def _check_against(mdp, episodes: list[list[_Row]], fail) -> None:
    T = mdp.transition
    A = mdp.n_actions
    T = T.tocsr() if scipy.sparse.issparse(T) else T.reshape(mdp.n_states * A, mdp.n_states)
    for ep in episodes:
        if len(ep) - 1 != mdp.horizon:
            fail(
                ep[-1].line,
                "step",
                f"episode {ep[0].episode} has {len(ep) - 1} actions, the MDP's horizon is "
                f"{mdp.horizon}",
            )
        for row, nxt in zip(ep[:-1], ep[1:], strict=True):
            s, a = row.state, row.action
            if not isinstance(s, int) or a is None:
                continue
            acts = [a] if isinstance(a, int) else sorted(a)
            ok = [b for b in acts if mdp.applicable[s, b]]
            if not ok:
                fail(row.line, "action", f"{_action_field(a)!r} is not applicable in this state")
            if isinstance(nxt.state, int):
                p = max(float(T[s * A + b, nxt.state]) for b in ok)
                if p <= 0.0:
                    fail(
                        nxt.line,
                        None,
                        f"this state cannot follow line {row.line} under the MDP "
                        f"(transition probability 0)",
                    )


def load(path, mdp=None) -> list[Trajectory]:
    """Read a demonstrations file (see the module docstring); see :func:`loads` for ``mdp``."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ValueError(f"{path}: cannot read ({exc.strerror})") from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        boms = {"UTF-32": (codecs.BOM_UTF32_LE, codecs.BOM_UTF32_BE),
                "UTF-16": (codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)}
        found = [name for name, marks in boms.items() if data.startswith(marks)]
        hint = f"{found[0]}: save it as UTF-8" if found else "Latin-1 or a binary file?"
        raise ValueError(f"{path}, line {line}: not UTF-8 text (byte {exc.start} is "
                         f"0x{data[exc.start]:02x}; {hint})") from None
    return loads(text, source=str(path), mdp=mdp)


def episodes_showing_grasp(trajectories) -> int:
    """How many trajectories observe a grasp force: a ``grab_*`` or ``release_*`` action named
    on its own (not ``grab``, ``release``, ``?`` or a set)."""
    forces = {int(a) for a in GRAB_ACTIONS | RELEASE_ACTIONS}
    return sum(any(isinstance(a, int) and a in forces for a in t.actions) for t in trajectories)
