"""DFSPH on CPU: steps in one launch on one thread, against one step at a time, and against threads.

    python benchmarks/dfsph_launch.py [--dp 0.02 0.012] [--t0 1.0] [--steps 100] [--rounds 6]

For each dp, variation 1 runs to `--t0` (the sloshing under way) and its state is kept; then,
from that state, in turns (the order rotating each round, so that the machine's drift hits
all alike), `--steps` steps are timed three ways:

- `launch`: one thread, `DfsphSolver.advance`, the steps in one launch (`tisph.dfsph.launch`);
- `step`: one thread, `DfsphSolver.step` one at a time (ten launches a step);
- `threads`: Taichi's thread pool (`parallel=True`), one step at a time, as runs above
  `solver_base.SERIAL_BELOW` particles go.

Prints each way's milliseconds a step (median and range) and the median of the rounds'
ratios.  Figures are printed, never asserted.
"""
import argparse
import statistics
import time
from pathlib import Path

SCENE = Path(__file__).resolve().parent.parent / "scenes" / "sloshing_v1.toml"


def compare(dp: float, t0: float, steps: int, rounds: int) -> None:
    from tisph.config import load_settings
    from tisph.schemes import new_solver

    settings = load_settings(SCENE, {"resolution.dp": dp, "time.scheme": "dfsph"})
    one, threads = new_solver(settings, parallel=False), new_solver(settings, parallel=True)
    for solver in (one, threads):
        solver.warm_up()
    while one.t < t0:
        assert one.advance(t0), one.reason
    saved = one.save_state()

    def timed(solver, by_launch: bool) -> float:
        solver.load_state(saved)
        target = solver.steps + steps
        t0 = time.perf_counter()
        while solver.steps < target:
            ok = solver.advance(max_steps=target - solver.steps) if by_launch else solver.step()
            assert ok, solver.reason
        return (time.perf_counter() - t0) / steps * 1e3

    ways = {"launch": lambda: timed(one, True), "step": lambda: timed(one, False),
            "threads": lambda: timed(threads, False)}
    names = list(ways)
    ms = {name: [] for name in names}
    for r in range(rounds):
        for name in names[r % 3:] + names[:r % 3]:
            ms[name].append(ways[name]())
    line = ", ".join(f"{name} {statistics.median(v):.2f} ms ({min(v):.2f}-{max(v):.2f})" for name, v in ms.items())
    ratios = {other: statistics.median(b / a for a, b in zip(ms["launch"], ms[other])) for other in ("step", "threads")}
    print(f"dp = {dp:g}, {one.n_particles} particles, {steps} steps from t = {saved['t']:.3f} s, {rounds} rounds: "
          f"{line}; launch faster than step {ratios['step']:.2f}x, than threads {ratios['threads']:.2f}x", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dp", type=float, nargs="+", default=[0.02, 0.012])
    ap.add_argument("--t0", type=float, default=1.0)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--rounds", type=int, default=6)
    args = ap.parse_args()
    for dp in args.dp:
        compare(dp, args.t0, args.steps, args.rounds)


if __name__ == "__main__":
    main()
