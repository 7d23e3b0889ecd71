"""Throughput of the solver on the thesis' variation 1, in particle-steps per second.

    python benchmarks/throughput.py [--dp 0.008 0.004] [--steps 200] [--arch cpu] [--precision f64]

For each dp: build the scene, compile (timed apart: warm_up takes one step and
restores the state), then time `--steps` Symplectic steps.  A second pass times
each phase alone (sort, force pass, integrator stages) with a device sync
around it, so the split adds up to about the step time.  Figures are printed,
never asserted: compare ratios measured in one run on one machine.
"""
import argparse
import time
from pathlib import Path

SCENE = Path(__file__).resolve().parent.parent / "scenes" / "sloshing_v1.toml"


def timed(fn, repeats: int, sync) -> float:
    sync()
    t0 = time.perf_counter()
    for _ in range(repeats):
        fn()
    sync()
    return (time.perf_counter() - t0) / repeats


def bench(dp: float, steps: int, arch: str, precision: str) -> dict:
    import taichi as ti

    from tisph.config import load_settings
    from tisph.solver import Solver

    s = load_settings(SCENE, {"resolution.dp": dp})
    t0 = time.perf_counter()
    solver = Solver(s, arch=arch, precision=precision)
    setup = time.perf_counter() - t0
    t0 = time.perf_counter()
    solver.warm_up()
    compile_s = time.perf_counter() - t0
    for _ in range(20):  # leave the first, atypical steps
        solver.step()
    step_s = timed(solver.step, steps, ti.sync)
    n = solver.n_particles
    dt = solver.dt
    phases = {
        "sort": timed(solver.grid.sort, steps, ti.sync),
        "forces": timed(lambda: solver.interaction.evaluate(solver.models), steps, ti.sync),
        "predictor": timed(lambda: solver.integrator.predictor(0.0, solver.tank_x(), 0.0), steps, ti.sync),
        "time_step": timed(lambda: solver.interaction.time_step(0.2), steps, ti.sync),
    }
    return {"dp": dp, "particles": n, "setup_s": setup, "compile_s": compile_s, "step_ms": 1e3 * step_s,
            "particle_steps_per_s": n / step_s, "dt": dt, "bytes_per_particle": solver.bytes_per_particle(),
            "phases_ms_per_call": {k: 1e3 * v for k, v in phases.items()}}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dp", type=float, nargs="+", default=[0.008, 0.004])
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--arch", default="cpu")
    p.add_argument("--precision", default="f64")
    a = p.parse_args()
    print(f"variation 1, {a.arch}, {a.precision}, {a.steps} steps after compilation")
    for dp in a.dp:
        r = bench(dp, a.steps, a.arch, a.precision)
        ph = r["phases_ms_per_call"]
        # per step: two sorts, two force passes, predictor + corrector (~2x predictor), one dt reduction
        split = {"sort": 2 * ph["sort"], "forces": 2 * ph["forces"], "integrate": 2 * ph["predictor"],
                 "dt": ph["time_step"]}
        total = sum(split.values())
        shares = "  ".join(f"{k} {100 * v / total:.0f}%" for k, v in split.items())
        print(f"dp={dp:g}: {r['particles']} particles, {r['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s "
              f"({r['step_ms']:.2f} ms/step, dt {r['dt']:.2e} s), compile {r['compile_s']:.1f} s, "
              f"{r['bytes_per_particle']:.0f} B/particle")
        print(f"    split of a step: {shares}  (phases sum to {total:.2f} ms)")


if __name__ == "__main__":
    main()
