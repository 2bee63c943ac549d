"""What happened to one ball, defined once (used by calibrate, table1, replay and the env).

Every ball ends with exactly one :class:`Outcome`, read from where it rests at the end:

- ``SORTED``: at rest in its type's bin (:data:`irl.domains.sorting.vocabulary.CORRECT_BIN`),
  however it got there (released, slipped off the pad during the release, or dropped into it);
- ``MISPLACED``: at rest in the other bin, or never put anywhere (still held, or still on the
  table where it was grasped from);
- ``DROPPED``: it left the gripper other than by a release (:attr:`Handling.dropped`) and rests
  outside both bins (on the table, off it, on a bin's rim), or a release let it bounce out.

``damaged`` is separate: a soft (clay) ball whose deepest permanent dent is deeper than the
visible depth (:mod:`sim.clay`), from any contact (pinch, drop, landing). Hard balls never
damage. :func:`classify` returns the outcome, the flag and a ``reason`` string.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from irl.domains.sorting.vocabulary import CORRECT_BIN, BallPosition, BallType


class Outcome(enum.Enum):
    """Where a ball ended: exactly one per ball."""

    SORTED = "sorted"
    MISPLACED = "misplaced"
    DROPPED = "dropped"


@dataclass(frozen=True)
class Handling:
    """The physical facts :func:`classify` needs, read from the simulator at the end of a ball.

    ``rest_bin``: BIN1 / BIN2 whose footprint the resting ball lies in, else None;
    ``held``: both pads still touch it; ``released``: a release primitive opened the jaws on it;
    ``dropped``: it left the gripper other than by a release at least once (``drops`` times);
    ``on_table``: at rest on the table top; ``dent_depth``: deepest permanent dent (m);
    ``visible_dent``: the depth an inspector sees (m); ``drop_action``: the primitive during
    which the last drop happened (or None).
    """

    ball_type: BallType
    rest_bin: BallPosition | None
    held: bool
    released: bool
    dropped: bool
    on_table: bool
    dent_depth: float
    visible_dent: float
    drops: int = 0
    drop_action: str | None = None


@dataclass(frozen=True)
class Classified:
    """:func:`classify`'s answer."""

    outcome: Outcome
    damaged: bool
    reason: str


def classify(h: Handling) -> Classified:
    """The one outcome of a ball (see the module docstring) and why."""
    t = BallType(h.ball_type)
    damaged = bool(t.soft and h.dent_depth > h.visible_dent)
    how = (f"dropped during {h.drop_action}" if h.dropped and h.drop_action
           else "dropped" if h.dropped else "released" if h.released else "never released")
    if h.held:
        outcome, where = Outcome.MISPLACED, "still held at the end"
    elif h.rest_bin is not None:
        right = h.rest_bin == CORRECT_BIN[t]
        outcome = Outcome.SORTED if right else Outcome.MISPLACED
        where = f"rests in {h.rest_bin.name.lower()} ({'correct' if right else 'wrong'} bin)"
    elif h.dropped or h.released:
        outcome = Outcome.DROPPED
        place = "on the table" if h.on_table else "outside the bins and the table"
        where = f"rests {place}" if h.dropped else f"bounced out of the bin, rests {place}"
    else:
        outcome, where = Outcome.MISPLACED, "left where it was"
    reason = f"{how}, {where}"
    if h.drops > 1:
        reason += f" ({h.drops} drops)"
    if t.soft:
        reason += (f"; deepest dent {h.dent_depth * 1e3:.2f} mm "
                   f"{'>' if damaged else '<='} {h.visible_dent * 1e3:.2f} mm visible")
    return Classified(outcome, damaged, reason)
