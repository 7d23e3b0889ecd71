import sys, numpy as np
from tisph.config import load_settings
from tisph.solver_base import new_solver
s=load_settings("scenes/sloshing_v1.toml", {"resolution.dp": 0.02, "time.scheme": "dfsph", "motion.amplitude":0.0, "physics.alpha":0.0})
sol=new_solver(s); sol._refresh()
p=sol.passes; ps=sol.particles
dt=5e-3; n=sol.active_fluid()
for rep in range(3):
    p.non_pressure(sol.models, 0.0)
    acc=ps.acc.to_numpy()
    p.begin(dt,1.0,ps.state.kappa,True); p.push(dt, ps.state.kappa)
    for it in range(1500):
        e=p.residual(dt,ps.state.kappa,False,n); p.push(dt, ps.state.kappa)
    st=ps.state.to_numpy(); f=st["kind"]==0
    v=st["v"]; x=st["x"]
    rows={}
    for zz in (0.01,0.03,0.05,0.29,0.55,0.59):
        sel=f&(np.abs(x[:,1]-zz)<0.005)
        rows[zz]=(np.abs(v[sel]).max(axis=0).round(5).tolist(), (st["rho"][sel]*st["kappa"][sel]).mean().round(1), 1000*9.81*(0.6-zz))
    side=f&(x[:,0]<0.015)
    print(rep, "err", f"{e:.1e}", rows, "side col |v| max", np.abs(v[side]).max(axis=0).round(5), "acc bottom row", np.abs(acc[f&(x[:,1]<0.015)]).max(axis=0).round(3))
    ps.state.v.from_numpy(np.zeros_like(st["v"]))  # keep x; reset v (static check)
