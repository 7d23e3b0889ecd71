"""The CPU's symmetric pair pass against the gather pass (the GPUs' one), interleaved in one process.

    python benchmarks/pair_passes.py [--dp 0.008 0.004] [--reps 6]

Two solvers of variation 1 are built side by side, one per pass; after compilation
and 20 steps each, blocks of 10 steps and then 10 force evaluations alone are timed
alternately, so the machine's drift hits both alike.  Printed, never asserted.
"""
import argparse
import time
from pathlib import Path

SCENE = Path(__file__).resolve().parent.parent / "scenes" / "sloshing_v1.toml"


def compare(dp: float, reps: int) -> str:
    import taichi as ti

    from tisph.config import load_settings
    from tisph.solver import Solver

    solvers = {name: Solver(load_settings(SCENE, {"resolution.dp": dp}), symmetric=name == "symmetric")
               for name in ("symmetric", "gather")}
    step = {name: 0.0 for name in solvers}
    force = dict(step)
    for s in solvers.values():
        s.warm_up()
        for _ in range(20):
            s.step()
    for _ in range(reps):
        for name, s in solvers.items():
            ti.sync()
            t0 = time.perf_counter()
            for _ in range(10):
                s.step()
            ti.sync()
            t1 = time.perf_counter()
            for _ in range(10):
                s.interaction.evaluate(s.models)
            ti.sync()
            step[name] += t1 - t0
            force[name] += time.perf_counter() - t1
    n, calls = solvers["symmetric"].n_particles, 10 * reps
    rate = {k: n * calls / v / 1e6 for k, v in step.items()}
    return (f"dp {dp:g}: {n} particles; a step: symmetric {1e3 * step['symmetric'] / calls:.2f} ms "
            f"({rate['symmetric']:.2f} M particle-steps/s), gather {1e3 * step['gather'] / calls:.2f} ms "
            f"({rate['gather']:.2f} M/s), {step['gather'] / step['symmetric']:.2f}x; the force pass alone: "
            f"{1e3 * force['symmetric'] / calls:.2f} against {1e3 * force['gather'] / calls:.2f} ms, "
            f"{force['gather'] / force['symmetric']:.2f}x")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dp", type=float, nargs="+", default=[0.008, 0.004])
    p.add_argument("--reps", type=int, default=6)
    a = p.parse_args()
    from tisph import backend

    backend.init("cpu", "f64")
    for dp in a.dp:
        print(compare(dp, a.reps), flush=True)


if __name__ == "__main__":
    main()
