import time, sys
from tisph.config import load_settings
from tisph.solver_base import new_solver
dp=float(sys.argv[1]) if len(sys.argv)>1 else 0.02
T=float(sys.argv[2]) if len(sys.argv)>2 else 1.0
s=load_settings("scenes/sloshing_v1.toml", {"resolution.dp": dp, "time.scheme": "dfsph"})
sol=new_solver(s)
t0=time.perf_counter(); sol.warm_up(); print("compile", time.perf_counter()-t0)
t0=time.perf_counter()
nxt=0.0
while sol.t < T:
    if not sol.advance(nxt): print("FAIL", sol.reason); break
    if sol.t >= nxt-1e-12:
        m=sol.measure()
        if round(sol.t*100)%10==0: print(f"t={sol.t:.3f} steps={sol.steps} dt={sol.dt:.2e} probes={[round(x,4) for x in m]} comp={sol.density_error():.4f}", sol.figures())
        nxt+=0.01
w=time.perf_counter()-t0
print("wall", w, "sim/wall", sol.t/w, "n", sol.n_particles)
