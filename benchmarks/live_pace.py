"""The live window's pace without its drawing: simulated seconds per wall second of the controller.

    python benchmarks/live_pace.py [SCENE] [--dp 0.02] [--rounds 6] [--budget 1.0] [--schemes]

Builds the live window's `Controller` for the scene (variation 1 by default) and, in one
process and alternating round by round, lets it step for `--budget` wall seconds as it does
(`Solver.advance`: several steps a launch) and made to take one step at a time
(`Solver.step`, what it did before), each round from the same state at t = 0.5 s.  Prints
each way's simulated seconds per wall second (median over the rounds) and their ratio; the
drawing's own cost on software Vulkan is in the README (40-60 ms a frame).  With
`--schemes`, two controllers instead, one a scheme (`time.scheme` wcsph and dfsph), each
stepping as the window does, alternating round by round from t = 0.5 s.  Figures are
printed, never asserted.
"""
import argparse
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", nargs="?", default=str(ROOT / "scenes" / "sloshing_v1.toml"))
    ap.add_argument("--dp", type=float, default=0.02)
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--budget", type=float, default=1.0)
    ap.add_argument("--schemes", action="store_true", help="WCSPH against DFSPH, both as the window steps")
    args = ap.parse_args()
    from tisph import backend

    backend.init("cpu", "f64")
    if args.schemes:
        return schemes(args)
    from tisph.config import load_settings
    from tisph.live.controller import Controller

    c = Controller(load_settings(args.scene, {"resolution.dp": args.dp}))
    solver = c.solver
    while solver.t < 0.5:  # past the start, and every kernel compiled on the way
        c.advance(1.0)
    start = solver.save_state()
    fused = solver.advance

    def one_by_one(t_stop=None, max_steps=None):
        return solver.step()

    pace = {"advance": [], "step": []}
    for _ in range(args.rounds):
        for way in pace:
            solver.advance = fused if way == "advance" else one_by_one
            solver.load_state(start)
            c.series_t.clear()
            c.series_eta.clear()
            c.advance(args.budget)
            pace[way].append(c.stats().sim_per_wall)
    solver.advance = fused
    print(f"{Path(args.scene).name} at dp = {args.dp:g} ({solver.n_particles} particles), {args.rounds} rounds "
          f"of {args.budget:g} s:")
    for way, values in pace.items():
        print(f"  {way:8s} sim/wall median {statistics.median(values):.4f}  (all: "
              f"{', '.join(f'{v:.4f}' for v in values)})")
    print(f"  ratio    {statistics.median(pace['advance']) / statistics.median(pace['step']):.2f}x")


def schemes(args) -> None:
    from tisph.config import load_settings
    from tisph.live.controller import Controller

    controllers, starts = {}, {}
    for scheme in ("wcsph", "dfsph"):
        c = controllers[scheme] = Controller(load_settings(args.scene, {"resolution.dp": args.dp,
                                                                        "time.scheme": scheme}))
        while c.solver.t < 0.5:
            c.advance(1.0)
        starts[scheme] = c.solver.save_state()
    pace = {scheme: [] for scheme in controllers}
    for _ in range(args.rounds):
        for scheme, c in controllers.items():
            c.solver.load_state(starts[scheme])
            c.series_t.clear()
            c.series_eta.clear()
            c.advance(args.budget)
            pace[scheme].append(c.stats().sim_per_wall)
    print(f"{Path(args.scene).name} at dp = {args.dp:g}, the live controller without drawing, {args.rounds} "
          f"rounds of {args.budget:g} s from t = 0.5 s:")
    for scheme, values in pace.items():
        print(f"  {scheme} sim/wall median {statistics.median(values):.4f}  (all: {', '.join(f'{v:.4f}' for v in values)})")
    print(f"  ratio {statistics.median(pace['dfsph']) / statistics.median(pace['wcsph']):.2f}x")


if __name__ == "__main__":
    sys.exit(main())
