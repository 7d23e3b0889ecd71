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
    r.add_argument("scene", nargs="?", help="scene file (TOML), e.g. scenes/sloshing_v1.toml")
    r.add_argument("--out", help="output directory")
    r.add_argument("--resume", metavar="DIR", help="continue the stopped run in DIR from its checkpoint "
                   "(its settings are kept; only --t-end may extend it)")
    r.add_argument("--t-end", type=float, help="simulated time, s (overrides time.t_end)")
    r.add_argument("--dp", type=float, help="particle spacing, m (overrides resolution.dp)")
    r.add_argument("--arch", default=None, help="cpu (default) or cuda")
    r.add_argument("--precision", default="f64", help="f64 (default) or f32")
    r.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override any scene key, e.g. --set physics.alpha=0.05 (repeatable)")
    r.add_argument("--force", action="store_true", help="overwrite an output directory that holds a run")
    from .render.commands import add_run_options

    add_run_options(r)  # --render, --fps, --color-max, --renderer
    sub.add_parser("keys", help="list every scene key with its default, unit and allowed values")
    i = sub.add_parser("inspect", help="print what a snapshot file (snapshots.h5) holds")
    i.add_argument("file")
    return p


def cmd_inspect(args) -> int:
    from .snapshots import SnapshotError, describe

    try:
        print(describe(Path(args.file)))
    except SnapshotError as e:
        raise ConfigError(str(e)) from None
    return 0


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


def _resumed_run(args):
    from .runner import Run
    from .snapshots import SnapshotError

    if args.scene or args.dp is not None or args.set or (args.out and Path(args.out) != Path(args.resume)):
        raise ConfigError("--resume DIR: continues with the stopped run's own settings; give no scene, "
                          "--out, --dp or --set (only --t-end)")
    try:
        return Run.resume(Path(args.resume), t_end=args.t_end,
                          arch=args.arch if args.arch_given else None)
    except SnapshotError as e:
        raise ConfigError(f"--resume {args.resume}: {e}") from None


def cmd_run(args) -> int:
    from . import backend
    from .render.commands import check_run_options, recorder_for
    from .runner import Run

    check_run_options(args)
    args.arch_given = args.arch is not None
    args.arch = args.arch or "cpu"
    if args.resume:
        run = _resumed_run(args)
        if args.t_end is not None:
            from .config import PARAM_BY_KEY

            PARAM_BY_KEY["time.t_end"].check(args.t_end, "--t-end: ")
        backend.init(run.arch, run.precision)
        run.frames = recorder_for(args, run.out_dir, run.arch)
    else:
        if not args.scene or not args.out:
            raise ConfigError("run: give a scene file and --out DIR (or --resume DIR)")
        settings = load_settings(args.scene, _overrides(args))
        out = Path(args.out)
        _check_out_dir(out, args.force)
        backend.init(args.arch, args.precision)
        from .motion import motion_from_settings

        motion_from_settings(settings)  # a bad motion file is an input error: find it before writing
        run = Run(settings, out, arch=args.arch, precision=args.precision, frames=recorder_for(args, out, args.arch))
    summary = run.execute()
    keys = ("status", "steps", "t_end", "wall_s", "compile_s", "particle_steps_per_s")
    shown = {k: summary[k] for k in keys}
    if "render" in summary:
        shown.update(frames=summary["render"]["frames"], movie=summary["render"]["movie"])
    print(json.dumps(shown))
    if run.signal_received is not None:
        print(f"tisph: interrupted at t = {summary['t_end']:.6g} s; a checkpoint is in {run.out_dir}; "
              f"continue with: tisph run --resume {run.out_dir}", file=sys.stderr)
        return 128 + int(run.signal_received)
    for warning in summary.get("warnings", []):
        print(f"tisph: warning: {warning}", file=sys.stderr)
    if summary["status"] != "ok":
        print(f"tisph: run {summary['status']}: {summary['reason']}", file=sys.stderr)
        return EXIT_UNSTABLE
    return 0


def main(argv=None) -> int:
    try:
        from .batch_cli import register

        parser = _parser()
        batch = register(parser)  # tisph bench, tisph sweep
        from .render.commands import register as register_pictures

        pictures = register_pictures(parser)  # tisph compare, tisph doctor
        from .live.command import register as register_live

        live = register_live(parser)  # tisph live
        args = parser.parse_args(argv)
        commands = {"run": cmd_run, "keys": cmd_keys, "inspect": cmd_inspect, **batch, **pictures, **live}
        return commands[args.command](args)
    except ConfigError as e:
        print(f"tisph: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ValueError as e:  # SnapshotError: a run directory that cannot be resumed
        from .snapshots import SnapshotError

        if not isinstance(e, SnapshotError):
            raise
        print(f"tisph: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("tisph: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
