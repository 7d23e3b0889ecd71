"""DFSPH with its neighbour list's gradient factors in 64 bits against 32, interleaved in one process.

    python benchmarks/dfsph_factor_precision.py [--dp 0.02 0.008] [--t0 0.5] [--steps 30] [--rounds 10]

Two DFSPH solvers of variation 1 (f64) are built side by side, one with `passes.FACTOR_TYPE`
f64 and one with f32 (the default), and run to `--t0`.  Then, round after round, each starts
from the same saved state and takes `--steps` steps as a run takes them (`advance`), timed, the order swapped every round, so
the machine's drift hits both alike.  Prints each round's ms a step, the median of the rounds'
ratios, the divergence iterations a step of each and how far their positions parted.
Figures are printed, never asserted.
"""
import argparse
import statistics
import time
from pathlib import Path

SCENE = Path(__file__).resolve().parent.parent / "scenes" / "sloshing_v1.toml"


def compare(dp: float, t0: float, steps: int, rounds: int) -> None:
    import numpy as np
    import taichi as ti

    import tisph.dfsph.passes as passes
    from tisph.config import load_settings
    from tisph.schemes import new_solver

    settings = load_settings(SCENE, {"resolution.dp": dp, "time.scheme": "dfsph"})
    solvers = {}
    for name, kind in (("f64", ti.f64), ("f32", ti.f32)):
        passes.FACTOR_TYPE = kind  # read as the field is made and as `neighbours` compiles
        solver = solvers[name] = new_solver(settings)
        solver.warm_up()
    passes.FACTOR_TYPE = ti.f32
    first = solvers["f64"]
    while first.t < t0:
        assert first.advance(t0), first.reason
    state = first.save_state()
    ms = {name: [] for name in solvers}
    for r in range(rounds):
        order = list(solvers) if r % 2 == 0 else list(solvers)[::-1]
        for name in order:
            solver = solvers[name]
            solver.load_state(state)
            solver._clear_figures()
            target, start = solver.steps + steps, time.perf_counter()
            while solver.steps < target:  # as runs take them: in one launch on one thread
                assert solver.advance(max_steps=target - solver.steps), solver.reason
            ms[name].append((time.perf_counter() - start) / steps * 1e3)
        print(f"round {r}: f64 {ms['f64'][-1]:.2f} ms a step, f32 {ms['f32'][-1]:.2f}, "
              f"ratio {ms['f64'][-1] / ms['f32'][-1]:.2f}", flush=True)
    x = {name: s.fluid_state()["x"] for name, s in solvers.items()}
    iterations = {name: s.figures()["divergence_iterations_mean"] for name, s in solvers.items()}
    print(f"dp = {dp:g}: {first.n_particles} particles, {steps} steps from t = {t0:g} s; median ratio "
          f"{statistics.median(a / b for a, b in zip(ms['f64'], ms['f32'])):.2f}; divergence iterations a step "
          f"{iterations['f64']:.2f} (f64), {iterations['f32']:.2f} (f32); positions parted by "
          f"{np.abs(x['f64'] - x['f32']).max():.1e} m")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dp", type=float, nargs="+", default=[0.02, 0.008])
    ap.add_argument("--t0", type=float, default=0.5)
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--rounds", type=int, default=10)
    args = ap.parse_args()
    for dp in args.dp:
        compare(dp, args.t0, args.steps, args.rounds)


if __name__ == "__main__":
    main()
