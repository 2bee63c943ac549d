"""Output files of the ``emirl`` commands, written atomically.

Every output (JSON, figures, recordings, frames, CSV) is first written to a temporary file in
the same folder and then renamed over the target (:func:`os.replace`), so an interrupted or
failed command leaves either the old file or the new one, never half of one.
"""

from __future__ import annotations

import functools
import json
import math
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


@functools.cache  # read once: os.umask sets it too, and frames are saved from a thread
def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` (its folder created); write the output there.

    On a normal exit the temporary file replaces ``path`` (with the permissions a new file
    gets); on any exception, KeyboardInterrupt included, it is removed and ``path`` is left
    as it was. The temporary name keeps the suffix, for writers that look at it.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp"
                                    + path.suffix)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically, creating its folder."""
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return path


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically, creating its folder."""
    return write_bytes(path, text.encode("utf-8"))


def _non_finite(value, where: str = "") -> str | None:
    """The key path of the first NaN or infinity in a JSON-like value, or None."""
    if isinstance(value, float) and not math.isfinite(value):
        return where or "(top level)"
    if isinstance(value, dict):
        items = value.items()
    elif isinstance(value, (list, tuple)):
        items = enumerate(value)
    else:
        return None
    for key, item in items:
        found = _non_finite(item, f"{where}.{key}" if where else str(key))
        if found is not None:
            return found
    return None


def write_json(path: str | Path, payload) -> Path:
    """Write ``payload`` as indented JSON (a trailing newline) to ``path`` atomically, creating
    its folder. NaN and infinities are not JSON: ValueError naming the first one's key."""
    try:
        text = json.dumps(payload, indent=2, allow_nan=False)
    except ValueError:
        where = _non_finite(payload)
        raise ValueError(f"{path}: not written, the value at {where!r} is not a finite number "
                         f"(JSON has no NaN or infinity)") from None
    return write_text(path, text + "\n")
