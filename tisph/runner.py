"""A batch run: step to t_end, write probe rows and snapshots as they come, then the summary.

Files in the run directory (docs/outputs.md describes them):
- probes.csv: `t,tank_x,<probe names...>`, one row per output interval, flushed
  row by row so a killed run leaves a readable file up to its last row;
- snapshots.h5 + snapshots.xdmf: particle snapshots every `output.snapshot_interval`;
- checkpoint.h5: the state to resume from (every `output.checkpoint_interval`, and
  when the run stops);
- summary.json: written last, to a temporary name and renamed;
- frames/ and movie.mp4 when a frame recorder is given (`tisph run --render`,
  `tisph.render.video`); the runner only calls it, so runs without one never
  import the renderer.

Ctrl-C or SIGTERM finishes the current step, writes a checkpoint and the summary
(`status = "interrupted"`) and the command exits non-zero.
"""
from __future__ import annotations

import json
import math
import signal
import sys
import time
from pathlib import Path

from . import __version__
from .config import Probe, Settings
from .files import source_hash, write_atomic
from .snapshots import (CHECKPOINT, SNAPSHOTS, XDMF, SnapshotError, SnapshotWriter, load_checkpoint,
                        save_checkpoint)
from .schemes import new_solver

RUN_FILES = ("probes.csv", "summary.json", SNAPSHOTS, CHECKPOINT)
EPS = 1e-12


class Progress:
    """One status line on a terminal (simulated time, steps/s, time left); silent otherwise."""

    def __init__(self, t_end: float, stream=sys.stderr, every_s: float = 1.0):
        self.t_end, self.stream, self.every_s = t_end, stream, every_s
        self.enabled = hasattr(stream, "isatty") and stream.isatty()
        self.start = self.last = time.perf_counter()
        self.t0 = None

    def update(self, t: float, steps: int, force: bool = False) -> None:
        now = time.perf_counter()
        if self.t0 is None:
            self.t0, self.steps0 = t, steps
        if not self.enabled or (now - self.last < self.every_s and not force):
            return
        self.last = now
        elapsed = now - self.start
        rate = (steps - self.steps0) / elapsed if elapsed > 0 else 0.0
        done = t - self.t0
        left = elapsed * (self.t_end - t) / done if done > 0 else float("nan")
        eta = f"{left:.0f} s" if math.isfinite(left) else "?"
        self.stream.write(f"\rt = {t:.3f} / {self.t_end:g} s  steps {steps}  {rate:.0f} steps/s  left {eta}   ")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


def settings_blob(s: Settings) -> dict:
    return {"values": s.values, "probes": [p.__dict__ for p in s.probes], "source": s.source,
            "base_dir": str(s.base_dir), "text": s.text}


def settings_from_blob(blob: dict, t_end: float | None = None) -> Settings:
    values = dict(blob["values"])
    if t_end is not None:
        values["time.t_end"] = t_end
    return Settings(values, [Probe(**p) for p in blob["probes"]], blob["source"], Path(blob["base_dir"]),
                    blob["text"])


class _StopSignals:
    """Turn SIGINT/SIGTERM into a flag the step loop checks after each step."""

    def __init__(self):
        self.received = None

    def __enter__(self):
        self._old = {s: signal.signal(s, self._handle) for s in (signal.SIGINT, signal.SIGTERM)}
        return self

    def _handle(self, signum, frame):
        self.received = signum

    def __exit__(self, *exc):
        for s, h in self._old.items():
            signal.signal(s, h)


class Run:
    """One run directory: a fresh run, or one resumed from its checkpoint."""

    new_solver = staticmethod(new_solver)  # builds the run's solver (the tests put a shared, restarted one here: conftest.py)

    def __init__(self, settings: Settings, out_dir: Path, arch: str = "cpu", precision: str = "f64",
                 progress_stream=sys.stderr, resume_state: tuple | None = None, frames=None):
        """`frames`: an object with `due(t)`, `due_at()`, `capture(solver)`, `start_fresh()`,
        `continue_from(t)` and `finish() -> dict` (tisph.render.video.FrameRecorder), or None."""
        self.settings, self.out_dir, self.arch, self.precision = settings, out_dir, arch, precision
        self.frames = frames
        self.progress_stream = progress_stream
        self.resume_state = resume_state
        self.signal_received = None

    @classmethod
    def resume(cls, out_dir: Path, t_end: float | None = None, arch: str | None = None,
               progress_stream=sys.stderr, frames=None) -> "Run":
        solver_state, run_state, blob = load_checkpoint(out_dir / CHECKPOINT)
        settings = settings_from_blob(blob, t_end)
        return cls(settings, out_dir, arch or run_state["arch"], run_state["precision"], progress_stream,
                   (solver_state, run_state), frames)

    # -- the loop -----------------------------------------------------------
    def execute(self) -> dict:
        s = self.settings
        self.out_dir.mkdir(parents=True, exist_ok=True)
        if not self.resume_state:  # --force: no file of an earlier run may pass for this one's
            for name in RUN_FILES + (XDMF,):
                (self.out_dir / name).unlink(missing_ok=True)
        t0 = time.perf_counter()
        solver = self.solver = self.new_solver(s, arch=self.arch, precision=self.precision)
        setup_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        solver.warm_up()
        compile_s = time.perf_counter() - t0

        book = self._start_books()
        if self.resume_state:
            solver.load_state(self.resume_state[0])
        frames = self.frames
        if frames is not None:
            frames.continue_from(solver.t) if self.resume_state else frames.start_fresh()
        t_end = s["time.t_end"]
        progress = Progress(t_end, self.progress_stream)
        csv = self._open_csv()
        snaps = self._open_snapshots()
        try:
            with _StopSignals() as stop:
                if not self.resume_state:
                    self._output(csv, snaps, book, snapshot=snaps is not None)
                if frames is not None and frames.due(solver.t):
                    frames.capture(solver)
                t_loop = time.perf_counter()
                out_s = 0.0
                while solver.t < t_end - EPS * t_end and stop.received is None:
                    if not solver.advance(self._next_event(book, frames, t_end)):
                        break
                    o0 = time.perf_counter()
                    if solver.t >= book["next_output"] - EPS or solver.t >= t_end - EPS * t_end:
                        self._output(csv, snaps, book, snapshot=snaps is not None
                                     and solver.t >= book["next_snapshot"] - EPS)
                    if book["checkpoint_every"] > 0 and solver.t >= book["next_checkpoint"] - EPS:
                        self._checkpoint(book)
                        book["next_checkpoint"] = _next_multiple(solver.t, book["checkpoint_every"])
                    if frames is not None and frames.due(solver.t):
                        frames.capture(solver)
                    out_s += time.perf_counter() - o0
                    progress.update(solver.t, solver.steps)
                book["wall_s"] += time.perf_counter() - t_loop - out_s
                book["output_s"] += out_s
                self.signal_received = stop.received
            status = "interrupted" if self.signal_received is not None and solver.status == "ok" else solver.status
            self._checkpoint(book)
        finally:
            csv.close()
            if snaps is not None:
                snaps.close()
            progress.update(solver.t, solver.steps, force=True)
            progress.close()
        summary = self._summary(book, status, setup_s, compile_s)
        if frames is not None:
            summary["render"] = frames.finish()
        write_atomic(self.out_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
        return summary

    # -- pieces -------------------------------------------------------------
    @staticmethod
    def _next_event(book, frames, t_end: float) -> float:
        """The time from which the loop below has something to do: an output, a checkpoint, a
        frame or the end.  `Solver.advance` stops at the first step that reaches it."""
        t = min(t_end - EPS * t_end, book["next_output"] - EPS)
        if book["checkpoint_every"] > 0:
            t = min(t, book["next_checkpoint"] - EPS)
        if frames is not None:
            t = min(t, frames.due_at())
        return t

    def _start_books(self) -> dict:
        if self.resume_state:
            return dict(self.resume_state[1])
        s = self.settings
        return {"rows": 0, "snapshots": 0, "next_output": 0.0, "next_snapshot": 0.0,
                "next_checkpoint": s["output.checkpoint_interval"],
                "checkpoint_every": s["output.checkpoint_interval"], "wall_s": 0.0, "output_s": 0.0,
                "arch": self.arch, "precision": self.precision}

    def _open_csv(self):
        path = self.out_dir / "probes.csv"
        if self.resume_state:  # keep the rows up to the checkpoint; the run writes the rest again
            keep = 1 + self.resume_state[1]["rows"]
            lines = path.read_text().splitlines(keepends=True) if path.exists() else []
            if len(lines) < keep:
                raise SnapshotError(f"{path}: has {len(lines) - 1} rows, the checkpoint expects {keep - 1}")
            write_atomic(path, "".join(lines[:keep]))
            return open(path, "a", buffering=1)
        f = open(path, "w", buffering=1)
        f.write(",".join(["t", "tank_x", *self.solver.probes.names]) + "\n")
        return f

    def _open_snapshots(self):
        s = self.settings
        if s["output.snapshot_interval"] <= 0:
            return None
        meta = {"version": __version__, "scene": s.text, "scene_name": s["scene.name"], "dp": s.dp, "h": s.h,
                "n_particles": self.solver.n_particles, "n_boundary": self.solver.particles.n_boundary,
                "precision": self.precision, "settings": json.dumps(s.values)}
        w = SnapshotWriter(self.out_dir, meta, append=self.resume_state is not None)
        if self.resume_state:
            w.keep_first(self.resume_state[1]["snapshots"])
        return w

    def _output(self, csv, snaps, book, snapshot: bool) -> None:
        solver = self.solver
        values = [solver.t, solver.tank_x(), *solver.measure()]
        csv.write(",".join(f"{v:.9g}" for v in values) + "\n")
        csv.flush()
        book["rows"] += 1
        book["max_density_error"] = max(book.get("max_density_error", 0.0), solver.density_error())
        book["next_output"] = _next_multiple(solver.t, self.settings["output.interval"])
        if snapshot:
            snaps.write(solver.t, solver.steps, solver.tank_x(), solver.snapshot_fields())
            book["snapshots"] += 1
            book["next_snapshot"] = _next_multiple(solver.t, self.settings["output.snapshot_interval"])

    def _checkpoint(self, book) -> None:
        save_checkpoint(self.out_dir, self.solver.save_state(), book, settings_blob(self.settings))

    def _summary(self, book, status, setup_s, compile_s) -> dict:
        solver, s = self.solver, self.settings
        wall_s = book["wall_s"]
        return {
            "scene": s["scene.name"], "scene_file": s.source, "version": __version__,
            "source_hash": source_hash(),
            "status": status, "reason": solver.reason or (f"signal {self.signal_received}"
                                                           if status == "interrupted" else ""),
            "arch": self.arch, "precision": self.precision, "dp": s.dp, "h": s.h, "c0": s.c0,
            "particles_fluid": solver.particles.n_fluid, "particles_boundary": solver.particles.n_boundary,
            "particles_excluded": sum(solver.excluded),
            "steps": solver.steps, "t_end": solver.t, "t_end_requested": s["time.t_end"],
            "neighbour_sorts": solver.sorts,
            "dt_last": solver.dt, "dt_floor_steps": solver.dt_floor_steps,
            "output_rows": book["rows"], "snapshots": book["snapshots"],
            "setup_s": setup_s, "compile_s": compile_s, "wall_s": wall_s, "output_s": book["output_s"],
            "particle_steps_per_s": solver.n_particles * solver.steps / wall_s if wall_s > 0 else 0.0,
            "bytes_per_particle": solver.bytes_per_particle(),
            "max_density_error": book.get("max_density_error", 0.0),
            "warnings": _warnings(book, solver.COMPRESSION_CURE),
            "still_level": solver.initial.still_level,
            "tank_length": solver.initial.length, "tank_height": solver.initial.height,
            "resumed": self.resume_state is not None,
            "scheme": s["time.scheme"],
            "models": {k.split(".", 1)[1]: s[k] for k in
                       ("physics.kernel", "physics.eos", "physics.viscosity", "physics.turbulence",
                        "physics.density_diffusion", "time.integrator")},
            **solver.summary_figures(),
            "settings": s.values,
        }


DENSITY_WARNING = 0.03  # weakly compressible SPH wants |rho/rho0 - 1| near 1% (docs/stability.md)


def _warnings(book, cure: str) -> list[str]:
    """What a finished run should tell its user even when it stayed stable; `cure`: the
    scheme's remedy for a compressed fluid (`COMPRESSION_CURE`)."""
    out = []
    err = book.get("max_density_error", 0.0)
    if err > DENSITY_WARNING:
        out.append(f"the fluid density varied by up to {100 * err:.1f}% (more than {100 * DENSITY_WARNING:.0f}%): {cure}")
    return out


def _next_multiple(t: float, interval: float) -> float:
    return (math.floor(t / interval + 1e-9) + 1) * interval


def run(settings: Settings, out_dir: Path, arch: str = "cpu", precision: str = "f64",
        progress_stream=sys.stderr) -> dict:
    """Run a scene to `time.t_end`; returns the summary (also written to out_dir)."""
    return Run(settings, out_dir, arch, precision, progress_stream).execute()
