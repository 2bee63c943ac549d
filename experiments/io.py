"""Output files of the ``emirl`` commands: the one JSON writer."""

from __future__ import annotations

import json
from pathlib import Path


def write_json(path: str | Path, payload) -> Path:
    """Write ``payload`` as indented JSON (a trailing newline) to ``path``, creating its folder."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(payload, indent=2) + "\n")
    return path
