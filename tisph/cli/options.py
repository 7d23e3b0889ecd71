"""What every command shares, once: exit codes, the parser that errs in one line, the fold of
--set/--t-end/--dp into scene overrides, and the --arch/--precision options.

The arch and precision values and their check are `tisph.archs` (no Taichi behind it), which
`tisph.backend.init` uses too.  Nothing here imports Taichi.
"""
from __future__ import annotations

import argparse
import sys

from .. import archs
from ..config import ConfigError, parse_override

EXIT_CASE_FAILED = 1  # tisph sweep: a case failed (the table is written all the same)
EXIT_BAD_INPUT = 2  # a mistake in the scene or the command: one line on stderr, nothing written
EXIT_UNSTABLE = 3  # the run (or a run of tisph compare) went unstable
EXIT_INTERRUPTED = 130  # Ctrl-C (a run stopped by a signal exits 128 + its number)


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, no usage dump
        raise ConfigError(message)


def overrides(args, dp: bool = True) -> dict:
    """The scene overrides a command's options give: every --set, then --t-end and --dp (`dp`: a
    single --dp is resolution.dp) where the command has them."""
    out = dict(parse_override(item) for item in args.set)
    if getattr(args, "t_end", None) is not None:
        out["time.t_end"] = args.t_end
    if dp and getattr(args, "dp", None) is not None:
        out["resolution.dp"] = args.dp
    return out


def add_target(p: argparse.ArgumentParser, arch_default: str | None = "cpu", what: str = "") -> None:
    """--arch and --precision (checked with tisph.archs.check when the command runs, resolved to a
    device with `resolve_target`)."""
    p.add_argument("--arch", default=arch_default, help="cpu (default), cuda, vulkan, or gpu (CUDA, else Vulkan)" + what)
    p.add_argument("--precision", default="f64", help="f64 (default) or f32" + what)


def resolve_target(args) -> None:
    """--arch and --precision as the run gets them (`tisph.archs.resolve`): gpu becomes cuda or
    vulkan, and f32 where a Vulkan device has no f64 and gpu was asked (said on stderr)."""
    args.arch, args.precision = archs.resolve(args.arch, args.precision, notice=sys.stderr)


def add_set(p: argparse.ArgumentParser, help: str) -> None:
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE", help=help)
