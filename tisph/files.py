"""Small file helpers with no Taichi behind them: atomic writes, the hash of tisph's own code."""
from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent


def write_atomic(path: Path, text: str) -> None:
    """Write to a temporary name, then rename: a reader sees the old file or the whole new one."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


@functools.cache
def source_hash() -> str:
    """A hash of every .py file of the tisph package (its path and its bytes), computed once a process.

    A run records it in summary.json and a sweep puts it into each case's id, so results of
    other code are never taken for this code's."""
    h = hashlib.sha256()
    for path in sorted(PACKAGE.rglob("*.py")):
        name, data = path.relative_to(PACKAGE).as_posix().encode(), path.read_bytes()
        h.update(b"%d:%s%d:" % (len(name), name, len(data)) + data)
    return h.hexdigest()[:16]
