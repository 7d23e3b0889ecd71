"""Variation 1 under DFSPH: sim/wall and the wave probe against the WCSPH ladder (docs/data/convergence)."""
import sys, time
import numpy as np
from tisph.config import load_settings
from tisph.solver_base import new_solver
from tisph.analysis import convergence as cv
from tisph.analysis.scoring import read_columns
dp = float(sys.argv[1]); T = float(sys.argv[2]); over = dict(a.split("=") for a in sys.argv[3:])
o = {"resolution.dp": dp, "time.scheme": "dfsph", **{k: float(v) for k, v in over.items()}}
s = load_settings("scenes/sloshing_v1.toml", o)
sol = new_solver(s); sol.warm_up()
rows, due = [], 0.0
t0 = time.perf_counter()
while sol.t < T:
    if not sol.advance(due):
        print("FAILED", sol.reason); break
    if sol.t >= due - 1e-12:
        rows.append([sol.t, *sol.measure()]); due += 0.01
wall = time.perf_counter() - t0
rows = np.array(rows)
print(f"dp={dp} {over} sim/wall={sol.t / wall:.3f} steps={sol.steps} dt_mean={sol.t / sol.steps:.2e}",
      {k: round(v, 4) for k, v in sol.figures().items()})
for ref_dp in ("0.02", "0.008", "0.005"):
    ref = read_columns(f"docs/data/convergence/sloshing_v1/dp_{ref_dp}/probes.csv")
    for k, name in ((1, "eta"), (3, "p_low")):
        e = cv.difference_rms(rows[:, 0], rows[:, k], ref["t"], ref[name], (0, T))
        print(f"  {name} RMS against WCSPH dp {ref_dp}: {e:.4g}")
np.savetxt(f"/tmp/dfsph_v1_{dp}_{'_'.join(f'{k}{v}' for k, v in over.items())}.csv", rows, delimiter=",")
