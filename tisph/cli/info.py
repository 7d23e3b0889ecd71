"""`tisph keys` (every scene key) and `tisph inspect FILE` (what a snapshot file holds)."""
from __future__ import annotations

from pathlib import Path

from ..config import ConfigError


def register(sub) -> dict:
    """Add `keys` and `inspect` to tisph's subcommands; returns {name: function(args) -> int}."""
    sub.add_parser("keys", help="list every scene key with its default, unit and allowed values")
    i = sub.add_parser("inspect", help="print what a snapshot file (snapshots.h5) holds")
    i.add_argument("file")
    return {"keys": cmd_keys, "inspect": cmd_inspect}


def cmd_inspect(args) -> int:
    from ..snapshots import SnapshotError, describe

    try:
        print(describe(Path(args.file)))
    except SnapshotError as e:
        raise ConfigError(str(e)) from None
    return 0


def cmd_keys(args) -> int:
    from ..config import PARAMS

    print("| key | default | unit | allowed | meaning |")
    print("| --- | --- | --- | --- | --- |")
    for p in PARAMS:
        default = str(p.default).lower() if p.kind is bool else repr(p.default) if p.kind is str else p.default
        print(f"| `{p.key}` | {default} | {p.unit} | {p.allowed()} | {p.doc} |")
    return 0
