"""The `tisph` command: its parser, one sub-command module each (`register(sub)` adds its
parser and returns its functions by name), and the dispatch.

Mistakes in the scene or the command end with one line on stderr and exit status 2
(`options.EXIT_BAD_INPUT`).  Building the parser imports no Taichi, Pillow, imageio or
matplotlib; a command imports what it needs when it runs.
"""
from __future__ import annotations

import sys

from ..config import ConfigError
from . import bench, info, live, pictures, run, sweep
from .options import EXIT_BAD_INPUT, EXIT_INTERRUPTED, Parser

COMMAND_MODULES = (run, info, bench, sweep, pictures, live)  # the order of `tisph --help`


def parser() -> tuple[Parser, dict]:
    """tisph's parser and {command name: function(args) -> exit status}."""
    p = Parser(prog="tisph", description="Weakly compressible SPH sloshing in moving 2-D tanks (Taichi).")
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser)
    commands = {}
    for module in COMMAND_MODULES:
        commands.update(module.register(sub))
    return p, commands


def main(argv=None) -> int:
    try:
        p, commands = parser()
        args = p.parse_args(argv)
        return commands[args.command](args)
    except ConfigError as e:
        print(f"tisph: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ValueError as e:  # SnapshotError: a run directory that cannot be resumed
        from ..snapshots import SnapshotError

        if not isinstance(e, SnapshotError):
            raise
        print(f"tisph: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("tisph: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
