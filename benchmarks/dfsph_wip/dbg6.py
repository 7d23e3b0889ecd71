import sys, numpy as np
from tisph.config import load_settings
from tisph.solver_base import new_solver
args=dict(a.split("=") for a in sys.argv[1:])
over={"resolution.dp": 0.02, "time.scheme": "dfsph", "motion.amplitude":0.0, "physics.alpha":float(args.get("alpha",0)),
      "dfsph.density_tolerance":float(args.get("tol",1e-3)), "dfsph.divergence_tolerance":float(args.get("tolv",1e-2)), "dfsph.max_iterations":int(args.get("cap",100)),
      "dfsph.dt_max":float(args.get("dt",5e-3)), "physics.visco_bound_factor": float(args.get("vbf", 0.0))}
s=load_settings("scenes/sloshing_v1.toml", over)
sol=new_solver(s)
if args.get("warm","1")=="0":
    orig=sol.passes.begin
    sol.passes.begin=lambda dt,warm,k,acc: orig(dt,0.0,k,acc)
if args.get("div","1")=="0":
    sol.settings.values["dfsph.divergence_tolerance"]=1e9
N=int(args.get("n",100))
for i in range(N):
    ok=sol.step()
    if i%(N//10)==0 or not ok:
        d=sol.fluid_state(); v=np.linalg.norm(d["v"],axis=1); j=np.argmax(v)
        print(i, ok, f"t={sol.t:.3f} vmean={v.mean():.2e} vmax={v.max():.2e} at {np.round(d['x'][j],3)} comp={sol.density_error():.4f}", sol.iterations)
    if not ok: print(sol.reason); break
