"""`tisph bench` and `tisph sweep`: the batch subcommands, hooked into tisph.cli's parser.

`register(parser)` adds both to `tisph`'s parser and returns their functions by
name, for `tisph.cli.main` to dispatch.
Their mistakes raise ConfigError like every other command (one line, exit 2).
"""
from __future__ import annotations

import argparse


def _bench(args) -> int:
    from .bench import command

    return command(args)


def _sweep(args) -> int:
    from .sweep import command

    return command(args)


COMMANDS = {"bench": _bench, "sweep": _sweep}


def register(parser) -> dict:
    """Add the subcommands to a parser (or its subparsers object); returns {name: function(args) -> int}."""
    from . import bench, sweep

    sub = parser
    if isinstance(parser, argparse.ArgumentParser):
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))

    b = sub.add_parser("bench", help="throughput (particle-steps/s), compile time, time by phase, memory")
    bench.add_arguments(b)
    b.set_defaults(func=_bench)
    s = sub.add_parser("sweep", help="run every combination of --vary values; score, tabulate and chart them")
    sweep.add_arguments(s)
    s.set_defaults(func=_sweep)
    return COMMANDS
