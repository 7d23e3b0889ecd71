"""The command-line side of pictures: `run --render`, `tisph compare`, `tisph doctor`.

`add_run_options` adds the frame options to `tisph run`; `recorder_for` turns them
into a `FrameRecorder` (checked before anything is written); `register` adds the
`compare` and `doctor` subcommands and returns their functions by name.  The
drawing is tisph.render's.  Nothing here imports Taichi, Pillow or imageio until a
command needs them, so a run without --render pays nothing.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from .. import archs
from ..config import ConfigError
from .options import EXIT_UNSTABLE, add_set, add_target, overrides, resolve_target

QUANTITY_NAMES = ("velocity", "vorticity")
RENDERERS = ("auto", "ggui", "fallback")
FPS_MAX = 1000.0


def add_run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--render", metavar="velocity|vorticity",
                   help="also write PNG frames (DIR/frames/) and DIR/movie.mp4, coloured by this")
    p.add_argument("--fps", type=float, help="frames per simulated second (default 30; with --render)")
    p.add_argument("--color-max", type=float, metavar="VALUE",
                   help="fix the colour range: 0..VALUE m/s, or -VALUE..VALUE 1/s (default: automatic)")
    p.add_argument("--renderer", metavar="auto|ggui|fallback",
                   help="GGUI (Vulkan) or the ti.GUI fallback; default auto, or $TISPH_RENDERER")


def _check_colour_options(args, what: str) -> None:
    quantity = getattr(args, what)
    if quantity is not None and quantity not in QUANTITY_NAMES:
        raise ConfigError(f"--{what.replace('_', '-')} {quantity!r}: must be one of {', '.join(QUANTITY_NAMES)}")
    if args.color_max is not None and not args.color_max > 0:
        raise ConfigError(f"--color-max {args.color_max:g}: must be > 0")
    if args.renderer is not None and args.renderer not in RENDERERS:
        raise ConfigError(f"--renderer {args.renderer!r}: must be one of {', '.join(RENDERERS)}")


def _needs_picture_packages(what: str, video: bool) -> None:
    import importlib.util

    wanted = ("PIL", "imageio", "imageio_ffmpeg") if video else ("PIL",)
    missing = [m for m in wanted if importlib.util.find_spec(m) is None]
    try:
        if not missing and video:
            import imageio_ffmpeg

            imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError as e:
        missing.append(f"ffmpeg ({e})")
    if missing:
        raise ConfigError(f"{what}: needs Pillow, imageio and imageio-ffmpeg (pip install -e .); missing: "
                          f"{', '.join(missing)}")


def check_run_options(args) -> None:
    """Mistakes in the frame options, before anything is written."""
    _check_colour_options(args, "render")
    if args.render is None and not args.resume:
        for flag, value in (("--fps", args.fps), ("--color-max", args.color_max), ("--renderer", args.renderer)):
            if value is not None:
                raise ConfigError(f"{flag}: only with --render")
    if args.fps is not None and not 0 < args.fps <= FPS_MAX:
        raise ConfigError(f"--fps {args.fps:g}: must be in (0, {FPS_MAX:g}]")


def recorder_for(args, out_dir: Path, arch: str):
    """A FrameRecorder for `tisph run`, or None.  A resumed run carries on with its stored frame settings."""
    stored = None
    if args.resume:
        from ..render.video import FrameRecorder

        stored = FrameRecorder.stored(out_dir)
        if stored is not None:
            for flag, given, kept in (("--render", args.render, stored["quantity"]),
                                      ("--fps", args.fps, stored["fps"])):
                if given is not None and given != kept:
                    raise ConfigError(f"{flag} {given}: this run's frames were drawn with {flag} {kept}")
        elif args.render is None and any(v is not None for v in (args.fps, args.color_max, args.renderer)):
            raise ConfigError("--fps, --color-max, --renderer: only with --render")
    quantity = args.render or (stored or {}).get("quantity")
    if quantity is None:
        return None
    _needs_picture_packages("--render", video=True)
    from ..render import detect
    from ..render.video import FrameRecorder

    fps = args.fps or (stored or {}).get("fps") or 30.0
    color_max = args.color_max if args.color_max is not None else (stored or {}).get("color_max")
    renderer = detect.choose(arch, args.renderer)
    return FrameRecorder(out_dir, quantity, fps, renderer, color_max)


# -- tisph compare --------------------------------------------------------------
def _add_compare(sub) -> None:
    c = sub.add_parser("compare", help="runs side by side at one time, on one colour scale (PNG)")
    c.add_argument("runs", nargs="+", metavar="RUN",
                   help="two or more, left to right: scene files (run here) or finished run directories "
                        "(their snapshots.h5)")
    c.add_argument("--at", type=float, help="simulated time, s")
    c.add_argument("--color", default="velocity", metavar="velocity|vorticity", help="colouring (default velocity)")
    c.add_argument("--out", help="the picture to write (.png)")
    c.add_argument("--dp", type=float, help="particle spacing for scene files, m")
    add_set(c, "override a scene key of the scene files (repeatable)")
    add_target(c, what=", for scene files")
    c.add_argument("--color-max", type=float, metavar="VALUE", help="fix the colour range (default: automatic)")
    c.add_argument("--renderer", metavar="auto|ggui|fallback", help="default auto, or $TISPH_RENDERER")


def cmd_compare(args) -> int:
    _check_colour_options(args, "color")
    archs.check(args.arch, args.precision)  # the device itself: resolve_target, before Taichi starts
    if len(args.runs) < 2:
        raise ConfigError("compare: give at least two scene files or run directories")
    if args.at is None or not args.at >= 0:
        raise ConfigError("compare: give --at T, the simulated time (s, >= 0)")
    if not args.out or Path(args.out).suffix.lower() != ".png":
        raise ConfigError(f"--out {args.out}: give a .png file to write")
    out = Path(args.out)
    if out.is_dir():
        raise ConfigError(f"--out {out}: is a directory")
    parent = next(p for p in (out.parent, *out.parent.parents) if p.exists() or p == Path("."))
    if not parent.is_dir() or not os.access(parent, os.W_OK):
        raise ConfigError(f"--out {out}: {parent} is not a writable directory")
    from .. import backend
    from ..render.compare import RunFailed, colour_range, label_models, resolve, shared_view, state_of

    scene_overrides = overrides(args)
    sources = [resolve(a, args.at, scene_overrides) for a in args.runs]
    if scene_overrides and all(s.settings is None for s in sources):
        raise ConfigError("--dp, --set: apply to scene files; every argument is a finished run")
    _needs_picture_packages("compare", video=False)
    resolve_target(args)
    backend.init(args.arch, args.precision)
    from ..render import detect
    from ..render.frame import render, save_png

    renderer = detect.choose(args.arch, args.renderer)
    try:
        states = [state_of(s, args.at, args.arch, args.precision) for s in sources]
    except RunFailed as e:
        print(f"tisph: {e}", file=sys.stderr)
        return EXIT_UNSTABLE
    shared_view(states)
    label_models(states)
    lo, hi = colour_range(states, args.color, args.color_max)
    out.parent.mkdir(parents=True, exist_ok=True)
    image = render(renderer, states, args.color, lo, hi)
    save_png(image, out)
    print(json.dumps({"out": str(out), "size": list(image.size), "t": [s.t for s in states],
                      "color": args.color, "range": [lo, hi], "renderer": renderer.name}))
    return 0


# -- tisph doctor ---------------------------------------------------------------
def cmd_doctor(args) -> int:
    """What works here: archs, the renderer, video encoding."""
    from ..render.doctor import report

    print(report())
    return 0


def register(sub) -> dict:
    """Add `compare` and `doctor` to tisph's subcommands; returns {name: function(args) -> int}."""
    _add_compare(sub)
    sub.add_parser("doctor", help="which archs (cpu, cuda, vulkan) and which renderer (GGUI or fallback) work here")
    return {"compare": cmd_compare, "doctor": cmd_doctor}
