"""`tisph sweep SCENE --vary KEY=V1,V2 ... --out DIR`: the options; tisph.sweep has the method
(the plan tisph.sweep_plan, the running tisph.sweep, the table and charts tisph.sweep_report)."""
from __future__ import annotations

from pathlib import Path

from .. import archs
from ..config import ConfigError
from .options import EXIT_CASE_FAILED, EXIT_INTERRUPTED, add_set, add_target, overrides, resolve_target

def register(sub) -> dict:
    """Add `sweep` to tisph's subcommands; returns {name: function(args) -> int}."""
    add_arguments(sub.add_parser("sweep", help="run every combination of --vary values; score, tabulate and "
                                               "chart them"))
    return {"sweep": command}


def add_arguments(p) -> None:
    from ..analysis.scoring import METRICS  # (NumPy; no Taichi)

    p.add_argument("scene", help="scene file (TOML), e.g. scenes/sloshing_v1.toml")
    p.add_argument("--vary", action="append", default=[], metavar="SECTION.KEY=V1,V2,...",
                   help="values of one scene key to sweep (repeatable; every combination runs)")
    p.add_argument("--out", required=True, help="sweep directory: cases/, sweep.csv, speed_accuracy.png")
    p.add_argument("--t-end", type=float, help="simulated time, s (overrides time.t_end)")
    p.add_argument("--dp", type=float, help="particle spacing, m (overrides resolution.dp)")
    add_target(p)
    add_set(p, "override a scene key in every case (repeatable)")
    p.add_argument("--workers", type=int, default=None,
                   help="local cases run at once (default: the number of CPU cores, at most the cases)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run the cases on this Dask scheduler instead")
    p.add_argument("--reference", default="auto",
                   help="auto (default: linear where it applies, else finest), linear, finest, or FILE.csv")
    p.add_argument("--column", help="probe to score (default: the first elevation probe)")
    p.add_argument("--window", metavar="T0,T1", help="score only t in [T0, T1] s")
    p.add_argument("--metric", default="rms", help="error on the chart: " + ", ".join(METRICS))


def command(args) -> int:
    from .. import sweep
    from ..analysis import scoring
    from ..sweep_plan import parse_vary, plan
    from ..sweep_report import choose_scoring, report

    archs.check(args.arch, args.precision)
    if args.metric not in scoring.METRICS:
        raise ConfigError(f"--metric {args.metric!r}: must be one of {', '.join(scoring.METRICS)}")
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers {args.workers}: must be an integer >= 1")
    if args.scheduler and args.workers is not None:
        raise ConfigError("--workers: the Dask cluster decides how many cases run at once; drop --workers")
    scene = Path(args.scene).resolve() if Path(args.scene).exists() else Path(args.scene)
    base = overrides(args)
    varies = [parse_vary(v) for v in args.vary]
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a directory")
    if not args.scheduler:  # the Dask workers may have a GPU this machine lacks
        resolve_target(args)
    cases = plan(scene, base, varies, out.absolute(), args.arch, args.precision)  # absolute: for Dask workers too
    sc = choose_scoring(cases[0].settings, args.reference, args.column, args.window, varies)
    out.mkdir(parents=True, exist_ok=True)
    interrupted = sweep.execute(cases, scene, args.arch, args.precision, out, args.workers, args.scheduler)
    keys = [k for k, _ in varies]
    report(out, cases, sc, args.metric, keys, f"{cases[0].settings['scene.name']}, {args.arch}, {args.precision}")
    if interrupted:
        return EXIT_INTERRUPTED
    return EXIT_CASE_FAILED if any(not c.result.get("summary") for c in cases) else 0
