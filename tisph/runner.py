"""A batch run: step to t_end, write probe rows as they come, then the summary.

Outputs in the run directory (documented in the README):
- probes.csv: `t,tank_x,<probe names...>`, one row per output interval, flushed
  row by row so a killed run leaves a readable file up to its last row;
- summary.json: written to a temporary name and renamed when complete.
"""
from __future__ import annotations

import json
import math
import os
import sys
import time
from pathlib import Path

from . import __version__
from .config import Settings
from .solver import Solver

RUN_FILES = ("probes.csv", "summary.json")


def write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


class Progress:
    """One status line on a terminal (simulated time, steps/s, time left); silent otherwise."""

    def __init__(self, t_end: float, stream=sys.stderr, every_s: float = 1.0):
        self.t_end, self.stream, self.every_s = t_end, stream, every_s
        self.enabled = hasattr(stream, "isatty") and stream.isatty()
        self.start = self.last = time.perf_counter()

    def update(self, t: float, steps: int, force: bool = False) -> None:
        now = time.perf_counter()
        if not self.enabled or (now - self.last < self.every_s and not force):
            return
        self.last = now
        elapsed = now - self.start
        rate = steps / elapsed if elapsed > 0 else 0.0
        left = elapsed * (self.t_end - t) / t if t > 0 else float("nan")
        eta = f"{left:.0f} s" if math.isfinite(left) else "?"
        self.stream.write(f"\rt = {t:.3f} / {self.t_end:g} s  steps {steps}  {rate:.0f} steps/s  left {eta}   ")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


def run(settings: Settings, out_dir: Path, arch: str = "cpu", precision: str = "f64",
        progress_stream=sys.stderr) -> dict:
    """Run a scene to `time.t_end`; returns the summary (also written to out_dir)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    t_end = settings["time.t_end"]
    interval = settings["output.interval"]
    t0 = time.perf_counter()
    solver = Solver(settings, arch=arch, precision=precision)
    setup_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    solver.warm_up()
    compile_s = time.perf_counter() - t0

    progress = Progress(t_end, progress_stream)
    names = solver.probes.names
    with open(out_dir / "probes.csv", "w", buffering=1) as csv:
        csv.write(",".join(["t", "tank_x", *names]) + "\n")

        def write_row():
            values = [solver.t, solver.tank_x(), *solver.measure()]
            csv.write(",".join(f"{v:.9g}" for v in values) + "\n")
            csv.flush()

        rows = 1
        write_row()
        next_output = interval
        t0 = time.perf_counter()
        measure_s = 0.0
        while solver.t < t_end - 1e-12 * t_end:
            if not solver.step():
                break
            if solver.t >= next_output - 1e-12 or solver.t >= t_end:
                m0 = time.perf_counter()
                write_row()
                measure_s += time.perf_counter() - m0
                rows += 1
                next_output = (math.floor(solver.t / interval + 1e-9) + 1) * interval
            progress.update(solver.t, solver.steps)
        wall_s = time.perf_counter() - t0 - measure_s
    progress.update(solver.t, solver.steps, force=True)
    progress.close()

    summary = {
        "scene": settings["scene.name"],
        "scene_file": settings.source,
        "version": __version__,
        "status": solver.status,
        "reason": solver.reason,
        "arch": arch,
        "precision": precision,
        "dp": settings.dp,
        "h": settings.h,
        "c0": settings.c0,
        "particles_fluid": solver.particles.n_fluid,
        "particles_boundary": solver.particles.n_boundary,
        "particles_excluded": sum(solver.excluded),
        "steps": solver.steps,
        "t_end": solver.t,
        "t_end_requested": t_end,
        "dt_last": solver.dt,
        "dt_floor_steps": solver.dt_floor_steps,
        "output_rows": rows,
        "setup_s": setup_s,
        "compile_s": compile_s,
        "wall_s": wall_s,
        "probe_s": measure_s,
        "particle_steps_per_s": solver.n_particles * solver.steps / wall_s if wall_s > 0 else 0.0,
        "bytes_per_particle": solver.bytes_per_particle(),
        "still_level": solver.initial.still_level,
        "models": {k.split(".", 1)[1]: settings[k] for k in
                   ("physics.kernel", "physics.eos", "physics.viscosity", "physics.density_diffusion",
                    "time.integrator")},
        "settings": settings.values,
    }
    write_atomic(out_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    return summary
