"""Static: the vertical velocity dt * a each column keeps after a converged density solve."""
import numpy as np
from tisph.config import load_settings
from tisph.solver_base import new_solver
s=load_settings("scenes/sloshing_v1.toml", {"resolution.dp": 0.02, "time.scheme": "dfsph", "motion.amplitude":0.0, "physics.alpha":0.0})
sol=new_solver(s); sol._refresh()
p=sol.passes; ps=sol.particles
dt=5e-3; n=sol.active_fluid()
for rep in range(3):
    p.non_pressure(sol.models, 0.0)
    p.begin(dt,1.0,ps.state.kappa,True); p.push(dt, ps.state.kappa)
    for it in range(3000):
        e=p.residual(dt,ps.state.kappa,False,n); p.push(dt, ps.state.kappa)
    st=ps.state.to_numpy(); f=st["kind"]==0
    x=st["x"]; v=st["v"]
    for name, sel in (("wall col", f&(x[:,0]<0.015)), ("2nd col", f&(np.abs(x[:,0]-0.03)<0.005)), ("bulk col", f&(np.abs(x[:,0]-0.865)<0.01))):
        o=np.argsort(x[sel][:,1]); zs=x[sel][o][:,1]; vz=v[sel][o][:,1]
        print(rep, name, f"err={e:.1e}", [(round(a,2), round(b*1e3/dt/9.81,1)) for a,b in zip(zs[::4], vz[::4])], "(z, a_z in mg)")
    ps.state.v.from_numpy(np.zeros_like(st["v"]))
