"""Throughput in particle-steps per second, compile time apart, and where a step goes.

    tisph bench [SCENE] [--dp 0.008 0.004 0.002] [--steps 100] [--arch cpu|cuda] [--json FILE]

For each dp, in a fresh child process (so that compile time and peak memory are
that dp's own): build the scene, compile (`Solver.warm_up` takes two steps and
restores the state), take a few steps to leave the start, then

1. time `--steps` steps as a run takes them (`Solver.advance`: on CPU the steps between
   two sorts in one launch): the throughput, all particles x steps / seconds, and the
   kernel launches a step;
2. time `--steps` more one at a time (`Solver.step`): plainly, for the time and the
   launches a step; then with a device sync around each phase of the step (neighbour
   search `grid.sort`, forces `interaction.evaluate`, integration: the integrator's
   stages and exclusion checks, the time-step rule `Solver.cfl_time_step`), for the split of a step;
   what is left of a step is `other` (motion, Python);
3. time the probes (`probes.measure`) and a snapshot write per call, and amortise
   them over the steps between two probe rows and two snapshots of the scene.

Figures are printed (and written with `--json`), never asserted: on a shared VM
timings drift; compare ratios measured in one run.  The options and the printout of
`tisph bench` are tisph.cli.bench.
"""
from __future__ import annotations

import json
import math
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .config import ConfigError, load_settings

DEFAULT_SCENE = Path(__file__).resolve().parent.parent / "scenes" / "sloshing_v1.toml"
DEFAULT_DPS = (0.008, 0.004, 0.002)
PHASES = ("neighbour_search", "forces", "pressure_solve", "integration", "time_step", "other")
PER_CALL = ("probes", "output")
SETTLE_STEPS = 10  # steps taken after compilation and before timing: the start is atypical


class PhaseTimer:
    """Wraps solver methods with a device sync on each side and sums their seconds by phase."""

    def __init__(self, solver, sync):
        self.sync = sync
        self.seconds = {p: 0.0 for p in PHASES[:-1]}
        self.targets = solver.timed_methods()

    def _wrap(self, fn, phase):
        def timed(*args, **kwargs):
            self.sync()
            t0 = time.perf_counter()
            out = fn(*args, **kwargs)
            self.sync()
            self.seconds[phase] += time.perf_counter() - t0
            return out
        return timed

    def __enter__(self):
        for obj, name, phase in self.targets:
            setattr(obj, name, self._wrap(getattr(obj, name), phase))
        return self

    def __exit__(self, *exc):
        for obj, name, _ in self.targets:
            delattr(obj, name)  # the instance attribute goes; the method shows through again


class LaunchCounter:
    """Counts Taichi kernel launches while active (a launch costs ~50 us of Python here, and on
    a GPU its latency decides a small case's speed)."""

    def __enter__(self):
        from taichi.lang import kernel_impl

        self.n, self._call = 0, kernel_impl.Kernel.__call__

        def counted(kernel, *args, **kwargs):
            self.n += 1
            return self._call(kernel, *args, **kwargs)

        kernel_impl.Kernel.__call__ = counted
        return self

    def __exit__(self, *exc):
        from taichi.lang import kernel_impl

        kernel_impl.Kernel.__call__ = self._call


def timed_calls(fn, repeats: int, sync) -> float:
    """Seconds a call of fn, over `repeats` calls between two syncs (benchmarks use it too)."""
    sync()
    t0 = time.perf_counter()
    for _ in range(repeats):
        fn()
    sync()
    return (time.perf_counter() - t0) / repeats


def timed_steps(solver, n: int, sync, one_by_one: bool = False) -> tuple[float, int, float]:
    """Take up to n steps, as runs take them (`advance`) or `one_by_one`; (seconds, steps taken,
    simulated time covered)."""
    sync()
    t0, sim0, steps0 = time.perf_counter(), solver.t, solver.steps
    while solver.steps - steps0 < n:
        left = n - (solver.steps - steps0)
        if not (solver.step() if one_by_one else solver.advance(max_steps=left)):
            break
    sync()
    return time.perf_counter() - t0, solver.steps - steps0, solver.t - sim0


def bench_one(scene: str, dp: float, steps: int, arch: str = "cpu", precision: str = "f64",
              overrides: dict | None = None) -> dict:
    """Benchmark one scene at one dp in this process; returns the figures."""
    import taichi as ti

    from . import backend
    from .snapshots import SnapshotWriter
    from .schemes import new_solver

    backend.init(arch, precision)
    s = load_settings(scene, {**(overrides or {}), "resolution.dp": dp})
    t0 = time.perf_counter()
    solver = new_solver(s, arch=arch, precision=precision)
    setup_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    solver.warm_up()
    compile_s = time.perf_counter() - t0
    timed_steps(solver, SETTLE_STEPS, ti.sync)
    sorts = solver.sorts
    with LaunchCounter() as launches:
        step_s, taken, sim = timed_steps(solver, steps, ti.sync)
    sorts = solver.sorts - sorts  # a sort serves steps while the particles stay within the cells' skin
    with LaunchCounter() as single_launches:
        single_s, single_taken, _ = timed_steps(solver, steps, ti.sync, one_by_one=True)
    with PhaseTimer(solver, ti.sync) as timer:
        split_s, split_taken, _ = timed_steps(solver, steps, ti.sync, one_by_one=True)
    if solver.status != "ok" or taken == 0 or single_taken == 0 or split_taken == 0:
        raise ConfigError(f"dp = {dp:g}: the run went unstable while benchmarking: {solver.reason}")
    per_step = {k: v / split_taken for k, v in timer.seconds.items()}
    per_step["other"] = max(0.0, split_s / split_taken - sum(per_step.values()))

    probes_s = timed_calls(lambda: solver.probes.measure(solver.models, solver.tank_x()), 10, ti.sync)
    with tempfile.TemporaryDirectory() as tmp:
        writer = SnapshotWriter(Path(tmp), {"dp": dp})
        output_s = timed_calls(lambda: writer.write(solver.t, solver.steps, solver.tank_x(), solver.snapshot_fields()),
                          2, ti.sync)
        writer.close()
    dt = sim / taken
    probe_every = max(1.0, s["output.interval"] / dt)  # steps between two probe rows
    snap_every = s["output.snapshot_interval"] / dt if s["output.snapshot_interval"] > 0 else math.inf
    per_step["probes"] = probes_s / probe_every
    per_step["output"] = output_s / snap_every if math.isfinite(snap_every) else 0.0
    n = solver.n_particles
    return {
        "scene": s["scene.name"], "scene_file": str(scene), "arch": arch, "precision": precision, "dp": dp,
        "particles": n, "particles_fluid": solver.particles.n_fluid, "steps": taken, "dt_mean": dt,
        "scheme": s["time.scheme"], "sim_s_per_wall_s": sim / step_s,
        "setup_s": setup_s, "compile_s": compile_s, "step_ms": 1e3 * step_s / taken,
        "particle_steps_per_s": n * taken / step_s, "sorts_per_step": sorts / taken,
        "step_ms_one_by_one": 1e3 * single_s / single_taken, "launches_per_step": launches.n / taken,
        "launches_per_step_one_by_one": single_launches.n / single_taken,
        "phases_ms_per_step": {k: 1e3 * v for k, v in per_step.items()},
        "phase_share": {k: v / sum(per_step.values()) for k, v in per_step.items()},
        "per_call_ms": {"probes": 1e3 * probes_s, "output": 1e3 * output_s},
        "peak_rss_bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,  # Linux: KiB
        "bytes_per_particle": solver.bytes_per_particle(),
        "models": {k: s[k] for k in s.values if k.startswith("physics.") and isinstance(s[k], str)}
        | {"time.integrator": s["time.integrator"]},
    }


def _child(argv: list[str]) -> int:
    """`python -m tisph.bench CHILD-JSON`: one dp, the figures as JSON on the last line of stdout."""
    job = json.loads(argv[0])
    try:
        result = bench_one(**job)
    except ConfigError as e:
        result = {"error": str(e)}
    print("\n" + json.dumps(result))
    return 0


def bench_in_child(job: dict) -> dict:
    p = subprocess.run([sys.executable, "-m", "tisph.bench", json.dumps(job)], stdout=subprocess.PIPE,
                       stdin=subprocess.DEVNULL, text=True)
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("{")]
    if p.returncode != 0 or not lines:
        raise RuntimeError(f"tisph bench: the benchmark of dp = {job['dp']:g} failed (exit {p.returncode})")
    result = json.loads(lines[-1])
    if "error" in result:
        raise ConfigError(result["error"])
    return result


if __name__ == "__main__":
    sys.exit(_child(sys.argv[1:]))
