"""Parameter sweeps: every combination of `--vary` values, each one `tisph run`, scored and charted.

    tisph sweep SCENE --vary resolution.dp=0.04,0.03 --vary physics.turbulence=none,sps --out DIR

- The cases are the cartesian product of the `--vary` options (the first one
  outermost), on top of the options every case shares (`--set`, `--t-end`, `--dp`).
  Any scene key can be varied; the values are checked against the key's
  declaration before anything runs, and so is every combination as a whole.
- Each case runs as `python -m tisph run` in a child process, in
  `DIR/cases/<id>`, where `<id>` is a hash of the case's settings (every scene
  key off its default, the probes, arch and precision). A case whose directory
  holds a `summary.json` with status `ok` or `unstable` is finished and never run
  again; one with status `interrupted` is continued from its checkpoint; anything
  else runs afresh. So a stopped sweep resumes where it stopped, and two sweeps
  that share a case share its run. The hash does not see the solver's code:
  after changing the physics, sweep into a new directory.
- Cases run in `--workers` local processes (Taichi's CPU threads are split between
  them), or on a Dask cluster with `--scheduler ADDRESS` (`dask.distributed`).
  Dask workers must see the scene file at the same path; results come back with
  the task, so they need not share the output directory.
- Each run's probe series is scored against a reference (`tisph.sweep_report`,
  `tisph.scoring`): the linear solution within its window, the finest run of the
  sweep, or a CSV.
- `DIR/sweep.csv` (written atomically) has one row per case;
  `DIR/speed_accuracy.png` charts error against wall time; `DIR/probes.png`
  shows the scored series against the reference.
"""
from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import os
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from . import scoring
from .config import PARAM_BY_KEY, ConfigError, Settings, load_settings, parse_override
from .sweep_report import (charts, choose_scoring, fmt, print_table, rows, say, score_cases, short, write_atomic,
                           write_csv)

FINISHED = ("ok", "unstable")  # statuses of a run that is done; anything else runs (again)
ARCHS, PRECISIONS = ("cpu", "cuda"), ("f64", "f32")  # as tisph.backend's (not imported: it loads Taichi)
EXIT_CASE_FAILED = 1


# -- the plan ----------------------------------------------------------------------
def parse_vary(text: str) -> tuple[str, list]:
    """`section.key=v1,v2,...` -> (key, checked values)."""
    if "=" not in text:
        raise ConfigError(f"--vary {text!r}: expected SECTION.KEY=V1,V2,... e.g. resolution.dp=0.02,0.01")
    key, raw = (s.strip() for s in text.split("=", 1))
    if key not in PARAM_BY_KEY:
        close = difflib.get_close_matches(key, list(PARAM_BY_KEY), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ConfigError(f"--vary {key}: unknown key{hint}; `tisph keys` lists every key")
    param = PARAM_BY_KEY[key]
    items = [v.strip() for v in raw.split(",")]
    if not raw or any(not v for v in items):
        raise ConfigError(f"--vary {text!r}: expected {key}=V1,V2,... with no empty value; "
                          f"{key} must be {param.allowed()}")
    values = []
    for item in items:
        value = param.check(parse_override(f"{key}={item}")[1], "--vary ")
        if value in values:
            raise ConfigError(f"--vary {key}: the value {item} is given twice")
        values.append(value)
    return key, values


def toml_value(value: Any) -> str:
    """A checked setting as TOML text for `--set key=value`."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    return json.dumps(value)  # a TOML basic string


@dataclass
class Case:
    index: int
    varied: dict[str, Any]
    overrides: dict[str, Any]
    settings: Settings
    id: str
    dir: Path
    result: dict = field(default_factory=dict)  # summary, returncode, ... once known
    ran_now: bool = False

    @property
    def label(self) -> str:
        return " ".join(f"{short(k)}={fmt(v)}" for k, v in self.varied.items()) or "base"


def case_id(settings: Settings, arch: str, precision: str) -> str:
    """A hash of the settings that decide a run's result: every key off its declared default, the probes,
    arch and precision.

    Keys at their default are left out so that a key added to the solver later (at a
    default that keeps the old behaviour) leaves finished cases finished.
    """
    values = {k: v for k, v in settings.values.items() if k not in PARAM_BY_KEY or v != PARAM_BY_KEY[k].default}
    blob = {"values": values, "probes": [p.__dict__ for p in settings.probes], "arch": arch,
            "precision": precision}
    return hashlib.sha256(json.dumps(blob, sort_keys=True, default=str).encode()).hexdigest()[:12]


def plan(scene: Path, base: dict[str, Any], varies: list[tuple[str, list]], out_dir: Path, arch: str,
         precision: str) -> list[Case]:
    """Every combination, each validated as a whole scene (a bad combination is an input error)."""
    keys = [k for k, _ in varies]
    for k in keys:
        if keys.count(k) > 1:
            raise ConfigError(f"--vary {k}: given twice; list all its values in one --vary")
        if k in base:
            raise ConfigError(f"--vary {k}: also given by --set, --dp or --t-end; give it in one place")
    cases = []
    for i, combo in enumerate(itertools.product(*[v for _, v in varies])):
        varied = dict(zip(keys, combo))
        overrides = {**base, **varied}
        try:
            s = load_settings(scene, overrides)
        except ConfigError as e:
            if not varied:
                raise
            label = " ".join(f"{k}={toml_value(v)}" for k, v in varied.items())
            raise ConfigError(f"--vary case {label}: {e}") from None
        cid = case_id(s, arch, precision)
        cases.append(Case(i, varied, overrides, s, cid, out_dir / "cases" / cid))
    return cases


def finished_summary(case_dir: Path) -> dict | None:
    """The summary of a finished run in `case_dir`, or None."""
    try:
        summary = json.loads((case_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    return summary if summary.get("status") in FINISHED else None


def _status(case_dir: Path) -> str | None:
    """The status in `case_dir`'s summary.json, finished or not (None: no readable summary)."""
    try:
        return json.loads((case_dir / "summary.json").read_text()).get("status")
    except (OSError, ValueError, AttributeError):
        return None


def _interrupted(case_dir: Path) -> bool:
    return _status(case_dir) == "interrupted" and (case_dir / "checkpoint.h5").exists()


def job_for(case: Case, scene: Path, arch: str, precision: str, threads: int | None) -> dict:
    """What a worker needs to run one case: the command, where, and how many CPU threads."""
    if _interrupted(case.dir):
        args = ["run", "--resume", str(case.dir), "--arch", arch]
    else:
        args = ["run", str(scene), "--out", str(case.dir), "--arch", arch, "--precision", precision, "--force"]
        for k, v in case.overrides.items():
            args += ["--set", f"{k}={toml_value(v)}"]
    return {"id": case.id, "dir": str(case.dir), "args": args, "threads": threads,
            "case": {"varied": case.varied, "overrides": case.overrides, "label": case.label}}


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


# -- the command ----------------------------------------------------------------------------
def add_arguments(p) -> None:
    p.add_argument("scene", help="scene file (TOML), e.g. scenes/sloshing_v1.toml")
    p.add_argument("--vary", action="append", default=[], metavar="SECTION.KEY=V1,V2,...",
                   help="values of one scene key to sweep (repeatable; every combination runs)")
    p.add_argument("--out", required=True, help="sweep directory: cases/, sweep.csv, speed_accuracy.png")
    p.add_argument("--t-end", type=float, help="simulated time, s (overrides time.t_end)")
    p.add_argument("--dp", type=float, help="particle spacing, m (overrides resolution.dp)")
    p.add_argument("--arch", default="cpu", help="cpu (default) or cuda")
    p.add_argument("--precision", default="f64", help="f64 (default) or f32")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a scene key in every case (repeatable)")
    p.add_argument("--workers", type=int, default=None,
                   help="local cases run at once (default: the number of CPU cores, at most the cases)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run the cases on this Dask scheduler instead")
    p.add_argument("--reference", default="auto",
                   help="auto (default: linear where it applies, else finest), linear, finest, or FILE.csv")
    p.add_argument("--column", help="probe to score (default: the first elevation probe)")
    p.add_argument("--window", metavar="T0,T1", help="score only t in [T0, T1] s")
    p.add_argument("--metric", default="rms", help="error on the chart: " + ", ".join(scoring.METRICS))


def command(args) -> int:
    from .cli import _overrides  # `tisph run`'s own handling of --set, --t-end, --dp

    for option, value, allowed in (("--arch", args.arch, ARCHS), ("--precision", args.precision, PRECISIONS),
                                   ("--metric", args.metric, scoring.METRICS)):
        if value not in allowed:
            raise ConfigError(f"{option} {value!r}: must be one of {', '.join(allowed)}")
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers {args.workers}: must be an integer >= 1")
    if args.scheduler and args.workers is not None:
        raise ConfigError("--workers: the Dask cluster decides how many cases run at once; drop --workers")
    scene = Path(args.scene).resolve() if Path(args.scene).exists() else Path(args.scene)
    base = _overrides(args)
    varies = [parse_vary(v) for v in args.vary]
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a directory")
    cases = plan(scene, base, varies, out.absolute(), args.arch, args.precision)  # absolute: for Dask workers too
    sc = choose_scoring(cases[0].settings, args.reference, args.column, args.window, varies)
    if args.arch == "cuda" and not args.scheduler:
        from .backend import cuda_available

        if not cuda_available():
            raise ConfigError("--arch cuda: CUDA is not available on this machine; --arch cpu works")
    out.mkdir(parents=True, exist_ok=True)

    todo = []
    for c in cases:
        summary = finished_summary(c.dir)
        if summary is not None:
            c.result = {"summary": summary, "returncode": 0}
        else:
            todo.append(c)
    cores = os.cpu_count() or 1
    workers = args.workers or max(1, min(cores, len(todo)))
    where = f"on the Dask scheduler {args.scheduler}" if args.scheduler else f"on {workers} local worker(s)"
    say(f"sweep: {len(cases)} case(s) in {out}; {len(cases) - len(todo)} finished before, "
         f"{len(todo)} to run {where}")
    by_id = {c.id: c for c in cases}
    count = [len(cases) - len(todo)]

    def done(job: dict, result: dict) -> None:
        c = by_id[job["id"]]
        _materialise(c, result)
        summary = finished_summary(c.dir)
        c.ran_now = True
        c.result = {**result, "summary": summary}
        if summary is None:
            c.result["status"] = "interrupted" if result["returncode"] in (130, 143) else "failed"
        count[0] += 1
        say(f"[{count[0]}/{len(cases)}] {c.label}: " + _describe(c))

    threads = None if args.scheduler else max(1, cores // workers)
    jobs = [job_for(c, scene, args.arch, args.precision, threads) for c in todo]
    interrupted = False
    try:
        with _TermAsInterrupt():
            if jobs and args.scheduler:
                run_dask(jobs, args.scheduler, done)
            elif jobs:
                run_local(jobs, workers, done)
    except KeyboardInterrupt:
        interrupted = True
        say("sweep: interrupted; the finished cases are kept, run the same command to go on")
    for c in cases:  # cases stopped by an interrupt say so
        if not c.result.get("summary") and "status" not in c.result:
            c.result["status"] = _status(c.dir) or "not run"
    score_cases(cases, sc)
    table = rows(cases, sc, args.metric)
    write_csv(out / "sweep.csv", table, [k for k, _ in varies])
    title = f"{cases[0].settings['scene.name']}, {args.arch}, {args.precision}"
    written = charts(out, cases, sc, args.metric, title)
    say(f"sweep: wrote {out / 'sweep.csv'}" + "".join(f", {p}" for p in written))
    print_table(table, [k for k, _ in varies])
    if interrupted:
        return 130
    return EXIT_CASE_FAILED if any(not c.result.get("summary") for c in cases) else 0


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
