"""WCSPH against DFSPH: simulated seconds per wall second on variation 1, in one process, interleaved.

    python benchmarks/schemes.py [--dp 0.02] [--t0 1.0] [--chunk 0.2] [--rounds 4]

Both solvers are built and compiled, run to `--t0` (the sloshing under way), then take turns:
each advances `--chunk` simulated seconds a round, timed. Prints each round's sim/wall and the
median of the rounds' ratios (DFSPH over WCSPH): the VM's speed swings hit both alike.
Figures are printed, never asserted.
"""
import argparse
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dp", type=float, default=0.02)
    ap.add_argument("--t0", type=float, default=1.0)
    ap.add_argument("--chunk", type=float, default=0.2)
    ap.add_argument("--rounds", type=int, default=4)
    args = ap.parse_args()
    from tisph.config import load_settings
    from tisph.schemes import new_solver

    solvers = {}
    for scheme in ("wcsph", "dfsph"):
        s = load_settings(ROOT / "scenes" / "sloshing_v1.toml", {"resolution.dp": args.dp, "time.scheme": scheme})
        solver = solvers[scheme] = new_solver(s)
        solver.warm_up()
        while solver.t < args.t0:
            assert solver.advance(args.t0), solver.reason
    ratios = []
    for r in range(args.rounds):
        rate = {}
        for scheme, solver in solvers.items():
            t_stop, t0, sim0 = solver.t + args.chunk, time.perf_counter(), solver.t
            while solver.t < t_stop - 1e-12:
                assert solver.advance(t_stop), solver.reason
            rate[scheme] = (solver.t - sim0) / (time.perf_counter() - t0)
        ratios.append(rate["dfsph"] / rate["wcsph"])
        print(f"round {r}: wcsph {rate['wcsph']:.4f}, dfsph {rate['dfsph']:.4f} simulated s per wall s; "
              f"ratio {ratios[-1]:.2f}", flush=True)
    d = solvers["dfsph"]
    print(f"dp = {args.dp:g}: {d.n_particles} particles; median ratio {statistics.median(ratios):.2f}; dfsph "
          f"{d.figures()}")


if __name__ == "__main__":
    main()
