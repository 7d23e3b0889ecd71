"""Still v1 tank at dp 0.02: mean and max |v| of the fluid over time, WCSPH against DFSPH."""
import sys, time
import numpy as np
from tisph.config import load_settings
from tisph.solver_base import new_solver
scheme = sys.argv[1]; T = float(sys.argv[2])
s = load_settings("scenes/sloshing_v1.toml", {"resolution.dp": 0.02, "time.scheme": scheme, "motion.amplitude": 0.0})
sol = new_solver(s); sol.warm_up()
t0 = time.perf_counter(); due = 0.25
while sol.t < T:
    assert sol.advance(due), sol.reason
    if sol.t >= due - 1e-12:
        v = np.linalg.norm(sol.fluid_state()["v"], axis=1)
        extra = sol.figures() if hasattr(sol, "figures") else {}
        print(f"{scheme} t={sol.t:.2f} steps={sol.steps} vmean={v.mean():.2e} vmax={v.max():.2e} wall={time.perf_counter()-t0:.1f}s",
              {k: round(v, 4) for k, v in extra.items()}, flush=True)
        due += 0.25
