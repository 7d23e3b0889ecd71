"""Parameter sweeps: every combination of `--vary` values, each one `tisph run`, scored and charted.

    tisph sweep SCENE --vary resolution.dp=0.04,0.03 --vary physics.turbulence=none,sps --out DIR

- The cases are the cartesian product of the `--vary` options (the first one
  outermost), on top of the options every case shares (`--set`, `--t-end`, `--dp`).
  Any scene key can be varied; the values are checked against the key's
  declaration before anything runs, and so is every combination as a whole.
- Each case runs as `python -m tisph run` in a child process, in
  `DIR/cases/<id>`, where `<id>` is a hash of the case's settings (every scene
  key off its default, the probes, arch and precision) and of tisph's code (the
  `source_hash` its runs record in summary.json; `tisph.sweep_plan`). A case whose
  directory holds a `summary.json` of this code with status `ok` or `unstable` is
  finished and never run again; one with status `interrupted` is continued from
  its checkpoint; anything else runs afresh. So a stopped sweep resumes where it
  stopped, two sweeps that share a case share its run, and after any change to
  tisph's code every case runs again (the old cases stay in their directories).
- Cases run in `--workers` local processes (Taichi's CPU threads are split between
  them), or on a Dask cluster with `--scheduler ADDRESS` (`dask.distributed`).
  Dask workers must see the scene file at the same path; results come back with
  the task, so they need not share the output directory.
- Each run's probe series is scored against a reference (`tisph.sweep_report`,
  `tisph.analysis.scoring`): the linear solution within its window, the finest run of the
  sweep, or a CSV.
- `DIR/sweep.csv` (written atomically) has one row per case;
  `DIR/speed_accuracy.png` charts error against wall time; `DIR/probes.png`
  shows the scored series against the reference.

The plan is tisph.sweep_plan, the table and charts tisph.sweep_report, the options
tisph.cli.sweep; this module runs the cases (`execute`).
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from pathlib import Path
from typing import Callable

from .config import ConfigError
from .files import write_atomic
from .sweep_plan import Case, finished_summary, job_for, say, status_of


# -- running ----------------------------------------------------------------------------
_children: set = set()  # local child processes, to pass an interrupt on
_children_lock = threading.Lock()


def run_case(job: dict) -> dict:
    """Run one case as `python -m tisph run` in a child process (also what a Dask worker calls).

    Returns the exit status, the last line of stderr, the seconds it took, and the
    run's summary.json and probes.csv as text (so a worker elsewhere can send them back).
    """
    case_dir = Path(job["dir"])
    case_dir.mkdir(parents=True, exist_ok=True)
    write_atomic(case_dir / "case.json", json.dumps({**job["case"], "command": ["tisph", *job["args"]]},
                                                     indent=2, default=str) + "\n")
    env = dict(os.environ)
    if job.get("threads"):
        env["TI_CPU_MAX_NUM_THREADS"] = str(job["threads"])
    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "tisph", *job["args"]], stdin=subprocess.DEVNULL,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                         start_new_session=True)  # interrupts reach it from the sweep, not the terminal
    with _children_lock:
        _children.add(p)
    try:
        _, err = p.communicate()
    finally:
        with _children_lock:
            _children.discard(p)
    out = {"returncode": p.returncode, "elapsed_s": time.perf_counter() - t0,
           "stderr": next((ln for ln in reversed(err.splitlines()) if ln.strip()), "")}
    for name, key in (("summary.json", "summary_json"), ("probes.csv", "probes_csv")):
        try:
            out[key] = (case_dir / name).read_text()
        except OSError:
            out[key] = None
    return out


def _interrupt_children() -> None:
    with _children_lock:
        for p in list(_children):
            try:
                p.send_signal(signal.SIGINT)  # the run checkpoints and writes status = "interrupted"
            except ProcessLookupError:
                pass


def _result_of(future) -> dict:
    """A task's result; a task that raised (a lost Dask worker, a disk error) is a failed case."""
    try:
        return future.result()
    except Exception as e:  # noqa: BLE001 - the sweep goes on; the case is reported as failed
        return {"returncode": None, "elapsed_s": 0.0, "stderr": f"the task failed: {e.__class__.__name__}: {e}",
                "summary_json": None, "probes_csv": None}


def run_local(jobs: list[dict], workers: int, done: Callable[[dict, dict], None]) -> None:
    """Run the jobs on `workers` local child processes at a time (threads only wait on them)."""
    with ThreadPoolExecutor(max_workers=workers) as pool:
        pending = {pool.submit(run_case, job): job for job in jobs}
        try:
            while pending:
                finished, _ = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
                for f in finished:
                    done(pending.pop(f), _result_of(f))
        except BaseException:
            for f in pending:
                f.cancel()
            _interrupt_children()
            raise


def run_dask(jobs: list[dict], address: str, done: Callable[[dict, dict], None]) -> None:
    """Run the jobs as tasks on the Dask cluster at `address`."""
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise ConfigError("--scheduler: needs dask.distributed (pip install 'dask[distributed]')") from None
    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as e:
        raise ConfigError(f"--scheduler {address}: cannot connect ({e.__class__.__name__}: {e})") from None
    with client:
        futures = {client.submit(run_case, job, key=f"tisph-case-{job['id']}", pure=False): job for job in jobs}
        try:
            for f in as_completed(futures):
                done(futures[f], _result_of(f))
        except BaseException:
            client.cancel(list(futures))
            raise


def _materialise(case: Case, result: dict) -> None:
    """Put a worker's files in the case directory where it ran elsewhere (no shared disk)."""
    case.dir.mkdir(parents=True, exist_ok=True)
    for name, key in (("probes.csv", "probes_csv"), ("summary.json", "summary_json")):
        if result.get(key) is not None and not (case.dir / name).exists():
            write_atomic(case.dir / name, result[key])


def execute(cases: list[Case], scene: Path, arch: str, precision: str, out: Path, workers: int | None = None,
            scheduler: str | None = None) -> bool:
    """Run the cases not finished before (with `workers` local processes, or on the Dask `scheduler`);
    fills each case's `result`.  Returns True where an interrupt (Ctrl-C, SIGTERM) stopped it."""
    todo = []
    for c in cases:
        summary = finished_summary(c.dir, c.source)
        if summary is not None:
            c.result = {"summary": summary, "returncode": 0}
        else:
            todo.append(c)
    cores = os.cpu_count() or 1
    workers = workers or max(1, min(cores, len(todo)))
    where = f"on the Dask scheduler {scheduler}" if scheduler else f"on {workers} local worker(s)"
    say(f"sweep: {len(cases)} case(s) in {out}; {len(cases) - len(todo)} finished before, "
        f"{len(todo)} to run {where}")
    by_id = {c.id: c for c in cases}
    count = [len(cases) - len(todo)]

    def done(job: dict, result: dict) -> None:
        c = by_id[job["id"]]
        _materialise(c, result)
        summary = finished_summary(c.dir)  # a Dask worker elsewhere may run other code: its result counts
        c.ran_now = True
        c.result = {**result, "summary": summary}
        if summary is None:
            c.result["status"] = "interrupted" if result["returncode"] in (130, 143) else "failed"
        count[0] += 1
        say(f"[{count[0]}/{len(cases)}] {c.label}: " + _describe(c))

    threads = None if scheduler else max(1, cores // workers)
    jobs = [job_for(c, scene, arch, precision, threads) for c in todo]
    interrupted = False
    try:
        with _TermAsInterrupt():
            if jobs and scheduler:
                run_dask(jobs, scheduler, done)
            elif jobs:
                run_local(jobs, workers, done)
    except KeyboardInterrupt:
        interrupted = True
        say("sweep: interrupted; the finished cases are kept, run the same command to go on")
    for c in cases:  # cases stopped by an interrupt say so
        if not c.result.get("summary") and "status" not in c.result:
            c.result["status"] = status_of(c.dir) or "not run"
    return interrupted


class _TermAsInterrupt:
    """SIGTERM stops a sweep as Ctrl-C does: the running cases checkpoint, the table is written."""

    def _raise(self, signum, frame):
        raise KeyboardInterrupt

    def __enter__(self):
        main = threading.current_thread() is threading.main_thread()
        self.old = signal.signal(signal.SIGTERM, self._raise) if main else None
        return self

    def __exit__(self, *exc):
        if self.old is not None:
            signal.signal(signal.SIGTERM, self.old)


def _describe(c: Case) -> str:
    s = c.result.get("summary")
    if not s:
        return f"{c.result.get('status', 'failed')} (exit {c.result.get('returncode')}): {c.result.get('stderr', '')}"
    took = f" in {c.result['elapsed_s']:.0f} s" if c.result.get("elapsed_s") else ""
    text = (f"{s['status']}{took}: {s['wall_s']:.1f} s stepping, {s['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s, "
            f"{s['particles_fluid'] + s['particles_boundary']} particles")
    return text + (f": {s['reason']}" if s["status"] != "ok" else "")
