"""`tisph run SCENE.toml --out DIR [...]` and `tisph run --resume DIR`.

Mistakes in the scene or the command end with one line on stderr and exit
status 2; nothing is written to the output directory before the settings are
known to be good.  Taichi is imported once they are; the renderer only with --render.
"""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from .. import archs
from ..config import ConfigError, load_settings
from . import pictures
from .options import EXIT_UNSTABLE, add_set, add_target, overrides, resolve_target


def register(sub) -> dict:
    """Add `run` to tisph's subcommands; returns {name: function(args) -> int}."""
    r = sub.add_parser("run", help="run a scene headless; write probes.csv and summary.json")
    r.add_argument("scene", nargs="?", help="scene file (TOML), e.g. scenes/sloshing_v1.toml")
    r.add_argument("--out", help="output directory")
    r.add_argument("--resume", metavar="DIR", help="continue the stopped run in DIR from its checkpoint "
                   "(its settings are kept; only --t-end may extend it)")
    r.add_argument("--t-end", type=float, help="simulated time, s (overrides time.t_end)")
    r.add_argument("--dp", type=float, help="particle spacing, m (overrides resolution.dp)")
    add_target(r, arch_default=None)  # None: not given (a resumed run keeps its own arch)
    add_set(r, "override any scene key, e.g. --set physics.alpha=0.05 (repeatable)")
    r.add_argument("--force", action="store_true", help="overwrite an output directory that holds a run")
    pictures.add_run_options(r)  # --render, --fps, --color-max, --renderer
    return {"run": cmd_run}


def _check_out_dir(out: Path, force: bool) -> None:
    from ..runner import RUN_FILES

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
    from ..runner import Run
    from ..snapshots import SnapshotError

    if args.scene or args.dp is not None or args.set or (args.out and Path(args.out) != Path(args.resume)):
        raise ConfigError("--resume DIR: continues with the stopped run's own settings; give no scene, "
                          "--out, --dp or --set (only --t-end)")
    try:
        return Run.resume(Path(args.resume), t_end=args.t_end,
                          arch=args.arch if args.arch_given else None)
    except SnapshotError as e:
        raise ConfigError(f"--resume {args.resume}: {e}") from None


def cmd_run(args) -> int:
    pictures.check_run_options(args)
    args.arch_given = args.arch is not None
    args.arch = args.arch or "cpu"
    archs.check(args.arch, args.precision)  # the device itself: resolve_target, before Taichi starts
    if args.resume:
        run = _resumed_run(args)
        if args.t_end is not None:
            from ..config import PARAM_BY_KEY

            PARAM_BY_KEY["time.t_end"].check(args.t_end, "--t-end: ")
        from .. import backend

        run.arch, run.precision = archs.resolve(run.arch, run.precision, notice=sys.stderr)
        backend.init(run.arch, run.precision)
        run.frames = pictures.recorder_for(args, run.out_dir, run.arch)
    else:
        if not args.scene or not args.out:
            raise ConfigError("run: give a scene file and --out DIR (or --resume DIR)")
        settings = load_settings(args.scene, overrides(args))
        out = Path(args.out)
        _check_out_dir(out, args.force)
        from .. import backend
        from ..motion import motion_from_settings
        from ..runner import Run

        resolve_target(args)
        backend.init(args.arch, args.precision)
        motion_from_settings(settings)  # a bad motion file is an input error: find it before writing
        run = Run(settings, out, arch=args.arch, precision=args.precision,
                  frames=pictures.recorder_for(args, out, args.arch))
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
