"""Where the methods fail: run the known failure modes and write docs/stability.md.

    python benchmarks/stability_map.py [--dp 0.025] [--t-end 3] [--out docs/stability.md]

Each case is the thesis' variation 1 with some settings changed (no viscosity or
diffusion, a large CFL number, a low sound speed, Verlet without its Euler steps,
single precision).  Each runs in its own process (the precision is fixed per
process) until t_end or until the solver flags it unstable.  The table gives the
outcome (stable to t_end, or the time and reason of failure), the largest density
error of the fluid seen at the samples, the noise of the wall pressure and the RMS
difference of the wave probe against the reference case.  Figures are printed and
written, never asserted; tests/test_stability.py keeps the failures that are quick
to reach on a small case.
"""
import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "scenes" / "sloshing_v1.toml"

# name: (what it changes, --set overrides, precision)
CASES = {
    "reference": ("thesis models: artificial alpha 0.01, delta-SPH 0.1, CFL 0.2", {}, "f64"),
    "no-dissipation": ("alpha = 0, no density diffusion",
                       {"physics.alpha": 0.0, "physics.density_diffusion": "none"}, "f64"),
    "no-viscosity": ("alpha = 0 (delta-SPH kept)", {"physics.alpha": 0.0}, "f64"),
    "no-diffusion": ("no density diffusion (alpha kept)", {"physics.density_diffusion": "none"}, "f64"),
    "cfl-0.4": ("CFL 0.4", {"time.cfl": 0.4}, "f64"),
    "cfl-0.6": ("CFL 0.6", {"time.cfl": 0.6}, "f64"),
    "cfl-1.0": ("CFL 1.0", {"time.cfl": 1.0}, "f64"),
    "coefsound-5": ("coefsound 5 (c0 = 12 m/s)", {"physics.coefsound": 5.0}, "f64"),
    "coefsound-2": ("coefsound 2 (c0 = 4.9 m/s)", {"physics.coefsound": 2.0}, "f64"),
    "verlet": ("Verlet, Euler step every 40", {"time.integrator": "verlet"}, "f64"),
    "verlet-no-euler": ("Verlet without its Euler steps",
                        {"time.integrator": "verlet", "time.verlet_steps": 10 ** 9}, "f64"),
    "f32": ("thesis models in single precision", {}, "f32"),
}
SAMPLE = 0.01  # s between samples of the probes and the density error


def run_one(name: str, dp: float, t_end: float) -> dict:
    """One case in this process; returns its figures (called through a subprocess)."""
    from tisph import backend

    _, overrides, precision = CASES[name]
    backend.init("cpu", precision)
    from tisph.config import load_settings
    from tisph.solver import Solver

    s = load_settings(SCENE, {**overrides, "resolution.dp": dp, "time.t_end": t_end})
    solver = Solver(s, precision=precision)
    rho0 = s["physics.rho0"]
    t, eta, p_wall, rho_err = [], [], [], 0.0
    wall0 = time.perf_counter()
    next_sample = 0.0
    while solver.t < t_end - 1e-9:
        if solver.t >= next_sample - 1e-12:
            values = solver.measure()
            t.append(solver.t)
            eta.append(float(values[0]))
            p_wall.append(float(values[1]))
            rho = solver.fluid_state()["rho"]
            rho_err = max(rho_err, float(np.abs(rho / rho0 - 1.0).max()))
            next_sample += SAMPLE
        if not solver.step():
            break
    return {"case": name, "status": solver.status, "reason": solver.reason, "t": solver.t,
            "steps": solver.steps, "wall_s": time.perf_counter() - wall0, "particles": solver.n_particles,
            "rho_err": rho_err, "series_t": t, "eta": eta, "p_wall": p_wall}


def pressure_noise(t, p) -> float:
    """RMS of the wall pressure about its 0.05 s running mean (Pa): the acoustic noise."""
    p = np.asarray(p)
    if len(p) < 11:
        return float("nan")
    smooth = np.convolve(p, np.ones(5) / 5, mode="same")
    return float(np.sqrt(np.mean((p - smooth)[5:-5] ** 2)))


def table(results: list[dict], dp: float, t_end: float) -> str:
    ref = next(r for r in results if r["case"] == "reference")
    ref_t, ref_eta = np.asarray(ref["series_t"]), np.asarray(ref["eta"])
    amp = np.nanmax(np.abs(ref_eta - ref_eta[0]))
    rows = ["| case | change | precision | outcome | max abs(rho/rho0 - 1) | wall-pressure noise (Pa) | "
            "eta RMS vs reference (% of response) | steps | wall (s) |",
            "|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        what, _, precision = CASES[r["case"]]
        if r["status"] == "ok":
            outcome = f"stable to {r['t']:.2f} s"
        else:
            outcome = f"**{r['status']} at t = {r['t']:.3f} s**: {r['reason'].split(' in step')[0]}"
        t, eta = np.asarray(r["series_t"]), np.asarray(r["eta"])
        n = min(len(t), len(ref_t))
        ok = np.isfinite(eta[:n]) & np.isfinite(ref_eta[:n])
        rms = np.sqrt(np.mean((eta[:n][ok] - ref_eta[:n][ok]) ** 2)) / amp if ok.any() else float("nan")
        rows.append(f"| {r['case']} | {what} | {precision} | {outcome} | {r['rho_err']:.3f} | "
                    f"{pressure_noise(t, r['p_wall']):.0f} | {100 * rms:.2g} | {r['steps']} | {r['wall_s']:.0f} |")
    return "\n".join(rows)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dp", type=float, default=0.025)
    p.add_argument("--t-end", type=float, default=3.0)
    p.add_argument("--cases", default=",".join(CASES))
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "stability.md")
    p.add_argument("--one", help=argparse.SUPPRESS)  # internal: run one case, print JSON
    a = p.parse_args()
    if a.one:
        print(json.dumps(run_one(a.one, a.dp, a.t_end)))
        return
    results = []
    for name in a.cases.split(","):
        cmd = [sys.executable, __file__, "--one", name, "--dp", str(a.dp), "--t-end", str(a.t_end)]
        done = subprocess.run(cmd, capture_output=True, text=True, check=True)
        r = json.loads(done.stdout.strip().splitlines()[-1])
        results.append(r)
        print(f"{name}: {r['status']} at t = {r['t']:.3f} s after {r['steps']} steps, {r['wall_s']:.0f} s "
              f"{r['reason'][:100]}", file=sys.stderr, flush=True)
    text = a.out.read_text() if a.out.exists() else ""
    marker = "<!-- table: benchmarks/stability_map.py -->"
    head = text.split(marker)[0] if marker in text else "# Stability map\n\n"
    a.out.write_text(f"{head}{marker}\n{table(results, a.dp, a.t_end)}\n\n"
                     f"Variation 1 (scenes/sloshing_v1.toml), dp = {a.dp:g} m, to t = {a.t_end:g} s, "
                     f"{results[0]['particles']} particles; made by `python benchmarks/stability_map.py "
                     f"--dp {a.dp:g} --t-end {a.t_end:g}`.\n")
    print(f"wrote {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
