"""One step's density-solve residuals after a settled start (tight solves for 40 steps)."""
import numpy as np
from tisph.config import load_settings
from tisph.solver_base import new_solver
s=load_settings("scenes/sloshing_v1.toml", {"resolution.dp": 0.02, "time.scheme": "dfsph", "motion.amplitude":0.0,
    "dfsph.density_tolerance":1e-5, "dfsph.divergence_tolerance":1e-3, "dfsph.max_iterations":2000})
sol=new_solver(s)
for i in range(40): sol.step()
p, ps = sol.passes, sol.particles
p.non_pressure(sol.models, 0.0)
dt = sol.flow_time_step(); n = sol.active_fluid()
k = ps.state.kappa
p.begin(dt, 1.0, k, True); p.push(dt, k)
errs=[]
for it in range(400):
    errs.append(p.residual(dt, k, False, n)); p.push(dt, k)
    if it == 0:
        d = ps.drho.to_numpy(); st = ps.state.to_numpy(); f = st["kind"] == 0
        al = p.alpha.to_numpy()
        dens_err = np.where(al > 0, np.abs(d) * dt * dt / np.where(al > 0, al, 1), 0)
        j = np.argsort(dens_err)[::-1][:8]
        print("largest first corrections at", [(tuple(np.round(st["x"][i], 3)), round(dens_err[i], 3)) for i in j])
print("dt", dt, [f"{e:.1e}" for e in errs[::25]])
