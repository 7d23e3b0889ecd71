"""What each viscosity and turbulence model costs a step, in one process: interleaved batches of steps.

    python benchmarks/model_cost.py RUN_DIR [--rounds 15] [--batch 20]

Builds four solvers of the run's settings from its checkpoint (`tisph run ... ` leaves one):
no model (artificial viscosity), laminar viscosity alone, laminar + SPS and laminar + the
mixing length, and lets them take turns at `--batch` steps (with `advance`, as runs take
them) for `--rounds` rounds, so that the VM's speed swings hit all four alike.  Prints each
one's ms a step (median and 10th percentile of the batches), particle-steps per second, and
the median of the rounds' ratios to no model.  Figures are printed, never asserted.
"""
import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

CASES = {"no model": {"physics.viscosity": "artificial", "physics.turbulence": "none"},
         "laminar": {"physics.viscosity": "laminar", "physics.turbulence": "none"},
         "laminar + SPS": {"physics.viscosity": "laminar", "physics.turbulence": "sps"},
         "laminar + mixing length": {"physics.viscosity": "laminar", "physics.turbulence": "mixing_length"}}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run_dir", type=Path, help="a run directory with a checkpoint.h5")
    p.add_argument("--rounds", type=int, default=15)
    p.add_argument("--batch", type=int, default=20, help="steps a solver takes in one turn")
    a = p.parse_args(argv)

    import tisph.backend

    tisph.backend.init("cpu", "f64")
    from tisph import runner, snapshots
    from tisph.solver import Solver
    from versus import interleaved

    checkpoint, _, blob = snapshots.load_checkpoint(a.run_dir / snapshots.CHECKPOINT)
    solvers = {}
    for name, choice in CASES.items():
        settings = runner.settings_from_blob(blob, t_end=checkpoint["t"] + 5.0)
        settings.values = {**settings.values, **choice}
        solver = Solver(settings)
        solver.warm_up()
        solver.load_state(checkpoint)
        solver.step()
        solvers[name] = solver
    seconds = interleaved(solvers, a.rounds, a.batch, "model_cost")
    n = solvers["no model"].n_particles
    print(f"dp = {solvers['no model'].settings.dp:g}, {n} particles, from t = {checkpoint['t']:.3f} s: "
          f"{a.rounds} rounds of {a.batch} steps each")
    base = np.array(seconds["no model"])
    for name in CASES:
        s = np.array(seconds[name])
        print(f"  {name:24s} {np.median(s) * 1e3:6.2f} ms a step (p10 {np.percentile(s, 10) * 1e3:.2f}), "
              f"{n / np.median(s) * 1e-6:.2f} M particle-steps/s, {np.median(s / base):.2f}x no model")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT / "benchmarks"))
    raise SystemExit(main())
