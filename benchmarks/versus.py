"""This tree against a git revision, in one process: interleaved batches of steps from a run's checkpoint.

    python benchmarks/versus.py REV RUN_DIR [--rounds 40] [--batch 20] [--refine] [--rev-first]

This VM's speed swings by up to 1.5x within minutes, which swamps a 10% change measured
by runs one after the other. Here both versions run in one process: `git archive REV
tisph` is unpacked as a package of its own (`tisph_at_REV`), each version builds a
solver from the checkpoint of RUN_DIR (`tisph run ... --t-end 2`), and they take turns
at `--batch` steps for `--rounds` rounds, so a swing hits both alike. Prints each
version's ms a step (median and 10th percentile of the batches), particle-steps per
second, and the speed ratio.

- `--refine` splits the checkpoint's state to dp / 2 (as `developed_flow.py --refine`
  does, with this tree's code) and loads that state into both versions.
- Where a solver's fields lie in memory moves its speed by ~5%: the one built first was
  the slower in most sessions here. Run once with and once without `--rev-first`.

Figures are printed, never asserted.
"""
import argparse
import importlib
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def unpack(rev: str, into: Path) -> str:
    """The package `tisph` at `rev`, unpacked under `into` as `tisph_at_<rev>`; returns its name."""
    sha = subprocess.run(["git", "rev-parse", "--short", rev], cwd=ROOT, check=True, capture_output=True,
                         text=True).stdout.strip()
    archive = subprocess.run(["git", "archive", sha, "tisph"], cwd=ROOT, check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    name = f"tisph_at_{sha}"
    (into / "tisph").rename(into / name)  # the package imports itself relatively only
    return name


def solver_of(package: str, run_dir: Path, state: dict | None):
    """A solver of `package` holding the checkpoint's state, or `state` (at dp / 2) if given."""
    runner = importlib.import_module(f"{package}.runner")
    snapshots = importlib.import_module(f"{package}.snapshots")
    solver_module = importlib.import_module(f"{package}.solver")
    checkpoint, _, blob = snapshots.load_checkpoint(run_dir / snapshots.CHECKPOINT)
    settings = runner.settings_from_blob(blob, t_end=checkpoint["t"] + 5.0)
    if state is not None:
        settings.values = {**settings.values, "resolution.dp": 0.5 * settings.dp}
    solver = solver_module.Solver(settings)
    solver.warm_up()
    solver.load_state(state if state is not None else checkpoint)
    solver.step()
    return solver


def take_steps(solver, n: int) -> bool:
    """n steps, several a launch where the version has `advance` (as runs take them), else one by one."""
    target = solver.steps + n
    while solver.steps < target:
        if not (solver.advance(max_steps=target - solver.steps) if hasattr(solver, "advance") else solver.step()):
            return False
    return True


def interleaved(solvers: dict, rounds: int, batch: int, who: str) -> dict:
    """Each solver's seconds a step in each round: the solvers take turns at `batch` steps for
    `rounds` rounds, so that the VM's swings hit them alike."""
    seconds = {name: [] for name in solvers}
    for _ in range(rounds):
        for name, solver in solvers.items():
            t0 = time.perf_counter()
            if not take_steps(solver, batch):
                raise SystemExit(f"{who}: {name}: {solver.reason}")
            seconds[name].append((time.perf_counter() - t0) / batch)
    return seconds


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("rev", help="the git revision to compare with (e.g. HEAD~3)")
    p.add_argument("run_dir", type=Path, help="a run directory with a checkpoint.h5 (tisph run ... --t-end 2)")
    p.add_argument("--rounds", type=int, default=40)
    p.add_argument("--batch", type=int, default=20, help="steps a version takes in one turn")
    p.add_argument("--refine", action="store_true", help="split the state to dp / 2 first")
    p.add_argument("--rev-first", action="store_true", help="build REV's solver first")
    a = p.parse_args(argv)

    sys.path.insert(0, str(ROOT))
    import tisph.backend

    tisph.backend.init("cpu", "f64")
    with tempfile.TemporaryDirectory() as tmp:
        old = unpack(a.rev, Path(tmp))
        sys.path.insert(0, tmp)
        importlib.import_module(f"{old}.backend")._current = tisph.backend._current  # one Taichi for both
        state = None
        if a.refine:
            sys.path.insert(0, str(ROOT / "benchmarks"))
            import developed_flow

            state = developed_flow.load(a.run_dir, refine=True).save_state()
        order = [old, "tisph"] if a.rev_first else ["tisph", old]
        solvers = {package: solver_of(package, a.run_dir, state) for package in order}
        seconds = interleaved(solvers, a.rounds, a.batch, "versus")
    n = solvers["tisph"].n_particles
    print(f"dp = {solvers['tisph'].settings.dp:g}, {n} particles, from t = {solvers['tisph'].t:.3f} s: "
          f"{a.rounds} rounds of {a.batch} steps each, {order[0]} built first")
    for package in order:
        ms = np.array(seconds[package]) * 1e3
        print(f"  {'this tree' if package == 'tisph' else a.rev + ' (' + package + ')'}: "
              f"{np.median(ms):.2f} ms a step (p10 {np.percentile(ms, 10):.2f}), "
              f"{n / np.median(ms) * 1e-3:.2f} M particle-steps/s (p10 rounds {n / np.percentile(ms, 10) * 1e-3:.2f})")
    ratios = np.array(seconds[old]) / np.array(seconds["tisph"])
    print(f"  this tree / {a.rev} speed: {np.median(ratios):.3f} (median of the rounds' ratios), "
          f"{np.median(seconds[old]) / np.median(seconds['tisph']):.3f} (ratio of the medians)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
