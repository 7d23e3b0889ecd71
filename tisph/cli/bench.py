"""`tisph bench [SCENE] [--dp ...]`: the options and the printout; the measuring is tisph.bench."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from .. import archs
from ..bench import DEFAULT_DPS, DEFAULT_SCENE, bench_in_child
from ..config import ConfigError, load_settings
from .options import add_set, add_target, overrides, resolve_target


def register(sub) -> dict:
    """Add `bench` to tisph's subcommands; returns {name: function(args) -> int}."""
    add_arguments(sub.add_parser("bench", help="throughput (particle-steps/s), compile time, time by phase, memory"))
    return {"bench": command}


def add_arguments(p, dps=None, steps: int = 100) -> None:
    """The options of `tisph bench` (benchmarks/throughput.py gives other defaults)."""
    p.add_argument("scene", nargs="?", help=f"scene file (default: {DEFAULT_SCENE.name}, the thesis' variation 1)")
    p.add_argument("--dp", type=float, nargs="+", default=list(dps) if dps else None,
                   help="particle spacings, m (default: 0.008 0.004 0.002 for variation 1, else the scene's)")
    p.add_argument("--steps", type=int, default=steps, help=f"timed steps per dp (default {steps})")
    add_target(p)
    add_set(p, "override a scene key (repeatable)")
    p.add_argument("--json", metavar="FILE", help="also write every figure to this JSON file")


def command(args) -> int:
    if args.steps < 1:
        raise ConfigError(f"--steps {args.steps}: must be an integer >= 1")
    archs.check(args.arch, args.precision)
    if args.scene is None and not DEFAULT_SCENE.exists():
        raise ConfigError("bench: give a scene file (the default scenes/sloshing_v1.toml is not installed here)")
    scene = str(Path(args.scene).resolve() if args.scene and Path(args.scene).exists() else args.scene
                or DEFAULT_SCENE)
    scene_overrides = overrides(args, dp=False)  # --dp is a list here: one child process each
    if "resolution.dp" in scene_overrides:
        raise ConfigError("--set resolution.dp: use --dp DP [DP ...]")
    settings = load_settings(scene, scene_overrides)  # a bad scene or --set fails here, once
    dps = args.dp or (list(DEFAULT_DPS) if args.scene is None else [settings.dp])
    for dp in dps:
        load_settings(scene, {**scene_overrides, "resolution.dp": dp})
    resolve_target(args)  # gpu: cuda or vulkan; a GPU arch this machine lacks fails here
    print(f"tisph bench: {settings['scene.name']} ({scene}), {args.arch}, {args.precision}, "
          f"{args.steps} steps after compilation")
    if args.arch == "vulkan" and archs.vulkan_device()["software"]:
        print(f"tisph bench: the Vulkan device is {archs.vulkan_device()['device']}, Mesa's software lavapipe on "
              "the CPU: these figures test the GPU code path, they are not a GPU's speed")
    results = []
    for dp in dps:
        print(f"bench: dp = {dp:g} ...", file=sys.stderr, flush=True)
        job = {"scene": scene, "dp": dp, "steps": args.steps, "arch": args.arch, "precision": args.precision,
               "overrides": scene_overrides}
        r = bench_in_child(job)
        results.append(r)
        print(format_result(r), flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps({"results": results}, indent=2) + "\n")
    return 0


def format_result(r: dict) -> str:
    short = {"neighbour_search": "search", "pressure_solve": "solve"}
    share = "  ".join(f"{short.get(k, k)} {100 * v:.0f}%" for k, v in r["phase_share"].items()
                      if v or k != "pressure_solve")  # WCSPH has no solve
    return (f"dp={r['dp']:g} ({r['scheme']}): {r['particles']} particles, {r['particle_steps_per_s'] / 1e6:.2f} M "
            f"particle-steps/s, {r['sim_s_per_wall_s']:.3g} simulated s per wall s "
            f"({r['step_ms']:.2f} ms/step, one by one {r['step_ms_one_by_one']:.2f}; dt {r['dt_mean']:.2e} s, "
            f"{r['sorts_per_step']:.2f} sorts/step, {r['launches_per_step']:.2f} launches/step against "
            f"{r['launches_per_step_one_by_one']:.2f}), "
            f"setup {r['setup_s']:.1f} s, "
            f"compile {r['compile_s']:.1f} s, peak {r['peak_rss_bytes'] / 2 ** 20:.0f} MiB, "
            f"{r['bytes_per_particle']:.0f} B/particle\n    split of a step taken one by one: {share}  "
            f"(probes {r['per_call_ms']['probes']:.2f} ms a call, a snapshot {r['per_call_ms']['output']:.0f} ms)")
