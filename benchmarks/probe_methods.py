"""Wave-height probes compared: kernel fraction vs the thesis' highest particle (Algorithm 1).

    python benchmarks/probe_methods.py [--dp 0.02 0.0125] [--t-end 4]

Runs variation 1 at each dp with both methods at x = 0.05 m and prints, per
method: the RMS difference to the linear reference over the first 2 s (where it
holds), the high-frequency noise (RMS of the series minus its 0.1 s running
mean), and the RMS difference between the two methods over the whole run.
"""
import argparse
from pathlib import Path

import numpy as np

SCENE = Path(__file__).resolve().parent.parent / "scenes" / "sloshing_v1.toml"


def series(dp: float, t_end: float):
    from tisph.config import Probe, load_settings
    from tisph.solver import Solver

    s = load_settings(SCENE, {"resolution.dp": dp, "time.t_end": t_end})
    s.probes = [Probe("fraction", "elevation", 0.05), Probe("max_particle", "elevation", 0.05,
                                                            method="max_particle")]
    solver = Solver(s)
    ts, rows = [0.0], [solver.measure()]
    next_t = 0.01
    while solver.t < t_end and solver.step():
        if solver.t >= next_t:
            ts.append(solver.t)
            rows.append(solver.measure())
            next_t += 0.01
    return solver, np.array(ts), np.array(rows)


def noise(t, y, window=0.1):
    k = max(1, int(round(window / np.median(np.diff(t)))))
    smooth = np.convolve(y, np.ones(k) / k, mode="same")
    inner = slice(k, len(y) - k)
    return float(np.sqrt(np.mean((y - smooth)[inner] ** 2)))


def main():
    from tisph.analysis.linear_sloshing import LinearSloshing

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dp", type=float, nargs="+", default=[0.02, 0.0125])
    p.add_argument("--t-end", type=float, default=4.0)
    a = p.parse_args()
    print("| dp (m) | method | RMS vs linear, 0-2 s (m) | noise (m) | RMS fraction - max_particle (m) |")
    print("| --- | --- | --- | --- | --- |")
    for dp in a.dp:
        solver, t, y = series(dp, a.t_end)
        ref = LinearSloshing(1.73, solver.initial.still_level, 0.025, 1.3).elevation(0.05, t)
        early = t <= 2.0
        between = float(np.sqrt(np.mean((y[:, 0] - y[:, 1]) ** 2)))
        for k, name in enumerate(("fraction", "max_particle")):
            rms = float(np.sqrt(np.mean((y[early, k] - ref[early]) ** 2)))
            print(f"| {dp:g} | {name} | {rms:.4f} | {noise(t, y[:, k]):.4f} | {between:.4f} |")


if __name__ == "__main__":
    main()
