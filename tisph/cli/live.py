"""`tisph live SCENE`: the sandbox window on a scene (options as `tisph run`, less the outputs).

The window and its controller are tisph.live's; they (and Taichi) load when the command runs.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

from .. import archs
from ..config import ConfigError, load_settings
from .options import add_set, add_target, overrides, resolve_target


def register(sub) -> dict:
    """Add `live` to tisph's subcommands; returns {name: function(args) -> int}."""
    p = sub.add_parser("live", help="open a window that runs a scene; switch models and move sliders while it runs")
    p.add_argument("scene", help="scene file (TOML), e.g. scenes/sloshing_v1.toml")
    p.add_argument("--dp", type=float, help="particle spacing, m (default: the scene's; 0.02 keeps it interactive)")
    add_target(p)
    add_set(p, "override a scene key")
    p.add_argument("--fps", type=float, default=20.0, help="frame rate to keep (steps per frame fill the rest)")
    p.add_argument("--frames", type=int, help="close after this many frames (scripts, smoke tests)")
    p.add_argument("--screenshot", type=Path, help="with --frames: save the last frame to this PNG")
    return {"live": cmd_live}


def cmd_live(args) -> int:
    if not args.fps > 0:
        raise ConfigError(f"--fps {args.fps:g}: must be a positive number")
    if args.frames is not None and args.frames < 1:
        raise ConfigError(f"--frames {args.frames}: must be at least 1")
    if args.screenshot is not None and (args.frames is None or args.screenshot.suffix.lower() != ".png"):
        raise ConfigError("--screenshot FILE.png: needs --frames N (the last frame is saved)")
    archs.check(args.arch, args.precision)  # the device itself: resolve_target, before Taichi starts
    settings = load_settings(args.scene, overrides(args))
    from .. import backend
    from ..render.detect import vulkan_status

    resolve_target(args)
    backend.init(args.arch, args.precision)
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise ConfigError("live: no display to open a window on (DISPLAY is not set); run it on a desktop, "
                          "or under xvfb-run for a screenshot")
    ok, why = vulkan_status(args.arch)
    if not ok:
        raise ConfigError(f"live: the window needs GGUI (Vulkan), which does not work here: {why}; "
                          "`tisph doctor` says more, `tisph run --render` works without it")
    from ..live.controller import Controller
    from ..live.window import LiveWindow

    window = LiveWindow(Controller(settings, args.arch, args.precision), fps=args.fps)
    window.run(frames=args.frames, screenshot=args.screenshot)
    return 0
