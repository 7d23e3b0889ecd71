"""Command line: `tisph run SCENE.toml --out DIR [...]`.

Mistakes in the scene or the command end with one line on stderr and exit
status 2; nothing is written to the output directory before the settings are
known to be good.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from .config import ConfigError, load_settings, parse_override

EXIT_BAD_INPUT = 2
EXIT_UNSTABLE = 3


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, no usage dump
        raise ConfigError(message)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="tisph", description="Weakly compressible SPH sloshing in moving 2-D tanks (Taichi).")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    r = sub.add_parser("run", help="run a scene headless; write probes.csv and summary.json")
    r.add_argument("scene", help="scene file (TOML), e.g. scenes/sloshing_v1.toml")
    r.add_argument("--out", required=True, help="output directory")
    r.add_argument("--t-end", type=float, help="simulated time, s (overrides time.t_end)")
    r.add_argument("--dp", type=float, help="particle spacing, m (overrides resolution.dp)")
    r.add_argument("--arch", default="cpu", help="cpu (default) or cuda")
    r.add_argument("--precision", default="f64", help="f64 (default) or f32")
    r.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override any scene key, e.g. --set physics.alpha=0.05 (repeatable)")
    r.add_argument("--force", action="store_true", help="overwrite an output directory that holds a run")
    sub.add_parser("keys", help="list every scene key with its default, unit and allowed values")
    return p


def cmd_keys(args) -> int:
    from .config import PARAMS

    print("| key | default | unit | allowed | meaning |")
    print("| --- | --- | --- | --- | --- |")
    for p in PARAMS:
        default = str(p.default).lower() if p.kind is bool else repr(p.default) if p.kind is str else p.default
        print(f"| `{p.key}` | {default} | {p.unit} | {p.allowed()} | {p.doc} |")
    return 0


def _overrides(args) -> dict:
    overrides = dict(parse_override(item) for item in args.set)
    if args.t_end is not None:
        overrides["time.t_end"] = args.t_end
    if args.dp is not None:
        overrides["resolution.dp"] = args.dp
    return overrides


def _check_out_dir(out: Path, force: bool) -> None:
    from .runner import RUN_FILES

    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a directory")
    if out.is_dir() and not force and any((out / f).exists() for f in RUN_FILES):
        raise ConfigError(f"--out {out}: already holds a run; use --force to overwrite it")
    parent = out if out.exists() else next((p for p in out.parents if p.exists()), Path("."))
    if not parent.is_dir():
        raise ConfigError(f"--out {out}: {parent} is a file, not a directory")
    if not os.access(parent, os.W_OK):
        raise ConfigError(f"--out {out}: not writable")


def cmd_run(args) -> int:
    from . import backend

    settings = load_settings(args.scene, _overrides(args))
    out = Path(args.out)
    _check_out_dir(out, args.force)
    backend.init(args.arch, args.precision)
    from .motion import motion_from_settings
    from .runner import run

    motion_from_settings(settings)  # a bad motion file is an input error: find it before writing
    summary = run(settings, out, arch=args.arch, precision=args.precision)
    keys = ("status", "steps", "t_end", "wall_s", "compile_s", "particle_steps_per_s")
    print(json.dumps({k: summary[k] for k in keys}))
    if summary["status"] != "ok":
        print(f"tisph: run {summary['status']}: {summary['reason']}", file=sys.stderr)
        return EXIT_UNSTABLE
    return 0


def main(argv=None) -> int:
    try:
        args = _parser().parse_args(argv)
        return {"run": cmd_run, "keys": cmd_keys}[args.command](args)
    except ConfigError as e:
        print(f"tisph: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("tisph: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
