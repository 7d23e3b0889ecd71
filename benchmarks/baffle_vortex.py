"""The vortices the baffle sheds, per run: circulation, peak vorticity and enstrophy near its tip.

    python benchmarks/baffle_vortex.py RUN_DIR [RUN_DIR ...] --out docs/data/baffle_vortex.json

Each RUN_DIR holds a finished run's `snapshots.h5` (a sweep's `cases/<id>/` or a `tisph run
--out DIR`). For every snapshot time the script takes the fluid particles in a window around
the baffle's tip, in the tank frame (|x - L/2| <= HALF_WIDTH, |z - z_tip| <= HALF_HEIGHT),
computes their vorticity (`tisph.render.vorticity`, the SPEC section 7 sum with the kernel
gradient corrected) and reports, per run and time:

- `circulation_pos`, `circulation_neg` (m^2/s): sum of omega V over the particles where omega
  is positive (counter-clockwise) or negative, V = m / rho; the strength of the two shed vortices;
- `omega_peak` (1/s): the 99th percentile of |omega| (a few particles at the tip do not set it);
- `enstrophy` (m^2/s^2): sum of omega^2 V / 2;
- `particles`: how many fluid particles the window holds;
- `circulation_net` (m^2/s): sum of omega V, the two vortices' balance;
- `coarse_omega_peak` (1/s), `coarse_enstrophy` (m^2/s^2): the same from omega averaged over
  square cells of COARSE = 0.04 m (volume-weighted), the coherent vortices without the
  particle-scale noise a weakly damped run carries (laminar nu = 1e-6 with SPS, Fig. 4.3).

The thesis' Figs. 4.3-4.5 are about these vortices; docs/validation.md reads the numbers to
say whether a turbulence model changes them at dp = 0.008 m.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tisph import backend  # noqa: E402
from tisph.render.quantities import fluid_values  # noqa: E402
from tisph.render.state import FlowState  # noqa: E402
from tisph.snapshots import read_snapshots  # noqa: E402

HALF_WIDTH = 0.2  # m either side of the baffle's centre line
HALF_HEIGHT = 0.15  # m above and below its tip
COARSE = 0.04  # m: the cells the coherent vorticity is averaged over (5 dp at dp = 0.008)


def window_figures(state: FlowState, settings: dict, tank_x: float) -> dict:
    """The figures of one snapshot's window round the baffle tip; `tank_x`: the tank's position S(t)."""
    centre = 0.5 * settings["tank.length"]
    tip = settings["baffle.height"]
    f = state.fluid
    omega = fluid_values("vorticity", state)
    x = state.x[f, 0] - tank_x
    z = state.x[f, 1]
    inside = (np.abs(x - centre) <= HALF_WIDTH) & (np.abs(z - tip) <= HALF_HEIGHT)
    w, volume = omega[inside], state.mass / state.rho[f][inside]
    # the coherent part: omega averaged (volume-weighted) over square cells of COARSE metres,
    # which the particle-scale noise of a weakly damped run averages out of
    cell = np.floor(np.column_stack([x[inside] - centre, z[inside] - tip]) / COARSE).astype(int)
    _, which = np.unique(cell, axis=0, return_inverse=True)
    which = which.ravel()
    cell_volume = np.bincount(which, volume)
    cell_omega = np.bincount(which, w * volume) / cell_volume
    return {"particles": int(inside.sum()),
            "circulation_net": float(np.sum(w * volume)),
            "coarse_omega_peak": float(np.abs(cell_omega).max()) if len(w) else 0.0,
            "coarse_enstrophy": float(0.5 * np.sum(cell_omega ** 2 * cell_volume)),
            "circulation_pos": float(np.sum(np.where(w > 0, w, 0.0) * volume)),
            "circulation_neg": float(np.sum(np.where(w < 0, w, 0.0) * volume)),
            "omega_peak": float(np.percentile(np.abs(w), 99.0)) if len(w) else 0.0,
            "enstrophy": float(0.5 * np.sum(w * w * volume))}


def run_figures(run_dir: Path) -> dict:
    data = read_snapshots(run_dir / "snapshots.h5")
    settings = json.loads(data["attrs"]["settings"])
    rows = []
    for snap_attrs, arrays in data["snapshots"]:
        state = FlowState.from_snapshot(data["attrs"], snap_attrs, arrays, run_dir / "snapshots.h5")
        rows.append({"t": round(float(snap_attrs["t"]), 3),
                     **window_figures(state, settings, float(snap_attrs["tank_x"]))})
    return {"run": str(run_dir), "scene": settings.get("scene.name"), "dp": settings.get("resolution.dp"),
            "viscosity": settings.get("physics.viscosity", "artificial"),
            "turbulence": settings.get("physics.turbulence", "none"), "times": rows}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--out", type=Path, help="write the figures as JSON here")
    args = ap.parse_args(argv)
    backend.init("cpu", "f64")  # the kernel gradient of the vorticity sum is the solver's ti.func
    results = [run_figures(r) for r in args.runs]
    for r in results:
        print(f"{r['scene']} dp={r['dp']} {r['viscosity']}/{r['turbulence']}  ({r['run']})")
        for row in r["times"]:
            print(f"  t={row['t']:5.2f}  n={row['particles']:5d}  G+={row['circulation_pos']:7.4f}  "
                  f"G-={row['circulation_neg']:7.4f}  G={row['circulation_net']:7.4f}  |w|99={row['omega_peak']:6.2f}  "
                  f"E={row['enstrophy']:7.4f}  coarse |w|max={row['coarse_omega_peak']:6.2f} "
                  f"E={row['coarse_enstrophy']:7.4f}")
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
