import sys, numpy as np
import tisph.dfsph.passes as P
P.RELAXATION=float(sys.argv[1])
from tisph.config import load_settings
from tisph.solver_base import new_solver
s=load_settings("scenes/sloshing_v1.toml", {"resolution.dp": 0.02, "time.scheme": "dfsph", "motion.amplitude":0.0, "physics.alpha":0.0})
sol=new_solver(s); sol._refresh()
p=sol.passes; ps=sol.particles
p.non_pressure(sol.models, 0.0)
dt=5e-3
p.begin(dt,0.0,ps.state.kappa_v,True)   # v* = v + dt acc
n=sol.active_fluid()
errs=[]
for it in range(60):
    e=p.residual(dt,ps.state.kappa_v,True,n); errs.append(e)
    p.push(1.0, ps.state.kappa_v)
print([f"{e:.2e}" for e in errs[::4]])
