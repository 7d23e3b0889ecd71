"""Throughput in a developed flow: steps timed from a run's checkpoint, not from rest.

    tisph run scenes/sloshing_v1.toml --out runs/v1 --t-end 2 --set output.snapshot_interval=0
    python benchmarks/developed_flow.py runs/v1 [--steps 600] [--refine]

From rest the particles sit on the lattice, so the pair loop's branches repeat from
particle to particle and are predicted; once the flow is developed they are not
(docs/benchmarks.md, issue 9). This loads the run directory's checkpoint and prints:
1. ms a step and particle-steps per second over `--steps` Symplectic steps taken as a
   run takes them (`Solver.advance`: several a launch), with the
   neighbour sorts the solver decides on, and sorts a step;
2. one force evaluation over the listed pairs and over the cells (which also lists
   them), interleaved in one process.

`--refine` first splits every fluid particle into four at dp / 2 (the few fluid
particles the dp / 2 lattice has beyond four times the coarse count are excluded)
and lets the state settle for 200 steps: a developed state at dp / 2 without the
run at dp / 2, which takes about 40 minutes here. Figures are printed, never
asserted; compare ratios measured in one session.
"""
import argparse
import time
from pathlib import Path

import numpy as np

SETTLE_STEPS = 200


def load(run_dir: Path, refine: bool):
    """A solver holding the checkpoint's state (split to dp / 2 with `refine`)."""
    from tisph.particles import EXCLUDED
    from tisph.runner import settings_from_blob
    from tisph.scene import FLUID
    from tisph.snapshots import CHECKPOINT, load_checkpoint
    from tisph.solver import Solver

    state, _, blob = load_checkpoint(run_dir / CHECKPOINT)
    settings = settings_from_blob(blob, t_end=state["t"] + 1.0)
    if not refine:
        solver = Solver(settings)
        solver.warm_up()
        solver.load_state(state)
        return solver
    coarse_dp = settings.dp
    settings.values = {**settings.values, "resolution.dp": 0.5 * coarse_dp}
    solver = Solver(settings)
    solver.warm_up()
    coarse, fine = state["particles"], solver.particles.state.to_numpy()
    fluid = coarse["kind"] == FLUID
    start, n_split = solver.particles.n_boundary, 4 * int(fluid.sum())
    if n_split > solver.particles.n_fluid:
        raise SystemExit(f"developed_flow: the dp/2 lattice has {solver.particles.n_fluid} fluid particles, "
                         f"fewer than 4 x {int(fluid.sum())}")
    q = 0.25 * coarse_dp
    offsets = np.array([[-q, -q], [q, -q], [-q, q], [q, q]])
    split = slice(start, start + n_split)
    for key in ("x", "x_n"):
        fine[key][split] = (coarse[key][fluid][:, None, :] + offsets).reshape(-1, 2)
    for key in ("v", "v_n"):
        fine[key][split] = np.repeat(coarse[key][fluid], 4, axis=0)
    for key in ("rho", "rho_n"):
        fine[key][split] = np.repeat(coarse[key][fluid], 4)
    fine["kind"][start + n_split:] = EXCLUDED
    solver.particles.restore(fine)
    solver.t = state["t"]
    solver.integrator.place_boundary(solver.motion.position(solver.t), solver.motion.velocity(solver.t))
    for _ in range(SETTLE_STEPS):
        if not solver.step():
            raise SystemExit(f"developed_flow: the refined state is unstable: {solver.reason}")
    return solver


def time_steps(solver, steps: int) -> tuple[float, float]:
    """(seconds a step, sorts a step), after one step to leave the loaded state."""
    import taichi as ti

    from tisph.bench import timed_steps

    solver.step()
    sorts = solver.sorts
    seconds, taken, _ = timed_steps(solver, steps, ti.sync)
    if taken < steps:
        raise SystemExit(f"developed_flow: {solver.reason}")
    return seconds / taken, (solver.sorts - sorts) / taken


def time_evaluations(solver, repeats: int = 8, calls: int = 20) -> dict[str, float]:
    """Median ms of one evaluation over the listed pairs and over the cells, interleaved."""
    import taichi as ti

    solver.measure()  # a fresh sort, and a list made from it
    it = solver.interaction
    kinds = {"listed pairs": True, "cells (and listing)": False} if it.has_list else {"cells": False}
    times = {name: [] for name in kinds}
    for _ in range(repeats):
        for name, listed in kinds.items():
            ti.sync()
            t0 = time.perf_counter()
            for _ in range(calls):
                it.evaluate(solver.models, listed=listed)
            ti.sync()
            times[name].append((time.perf_counter() - t0) / calls * 1e3)
    return {name: float(np.median(t)) for name, t in times.items()}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run_dir", type=Path, help="a run directory with a checkpoint.h5 (tisph run ... --t-end 2)")
    p.add_argument("--steps", type=int, default=600, help="steps to time (default 600)")
    p.add_argument("--refine", action="store_true", help="split the state to dp / 2 first")
    a = p.parse_args(argv)
    solver = load(a.run_dir, a.refine)
    from tisph.scene import FLUID

    n = solver.n_particles
    in_play = int((solver.particles.state.kind.to_numpy() == FLUID).sum())
    step_s, sorts = time_steps(solver, a.steps)
    print(f"dp = {solver.settings.dp:g}: {n} particles ({in_play} fluid in play), from t = "
          f"{solver.t:.3f} s: {step_s * 1e3:.2f} ms a step, {n / step_s / 1e6:.2f} M particle-steps/s, "
          f"{sorts:.2f} sorts a step")
    evals = time_evaluations(solver)
    print("one evaluation: " + ", ".join(f"{name} {ms:.2f} ms" for name, ms in evals.items()))
    if solver.interaction.neighbour_count is not None:
        count = sum(solver.interaction.listed_partners())
        print(f"listed partners a particle (both sides, within 2h + skin): mean {count.mean():.1f}, "
              f"max {count.max()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
