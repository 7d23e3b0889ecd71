"""Shared test set-up: Taichi on CPU in f64, and small scenes built from dicts."""
import copy
import os
from pathlib import Path

import pytest

from tisph import backend
from tisph.config import settings_from_dict

ROOT = Path(__file__).resolve().parent.parent
SCENES = ROOT / "scenes"


def _offline_cache_per_worker() -> None:
    """Taichi's offline cache of compiled kernels, one folder per pytest-xdist worker (the
    command-line runs a test starts inherit it), with room for the whole suite's kernels.

    In one shared folder the workers' and their child processes' end-of-run writes
    contend for its lock, and a writer that fails it loses all its new kernels ("Lock ...
    failed"); and Taichi's default cap of 100 MB, which the suite's kernels pass, evicts a
    quarter of them at every exit (least recently used).  Either leaves a "warm" cache cold.
    The folders are under TISPH_TEST_TICACHE (default ~/.cache/taichi/tisph-tests); the
    variable is set here in every worker, since workers inherit the controller's."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
    base = Path(os.environ.get("TISPH_TEST_TICACHE", Path.home() / ".cache" / "taichi" / "tisph-tests"))
    os.environ["TI_OFFLINE_CACHE_FILE_PATH"] = str(base / worker)
    os.environ["TI_OFFLINE_CACHE_MAX_SIZE_OF_FILES"] = str(1 << 30)  # 1 GiB (a C int)


_offline_cache_per_worker()
backend.init("cpu", "f64")


def merge(base: dict, extra: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in extra.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = merge(out[k], v)
        else:
            out[k] = v
    return out


SMALL_TANK = {
    "tank": {"length": 0.3, "height": 0.3, "lid": False},
    "fluid": {"depth": 0.2},
    "resolution": {"dp": 0.01},
    "physics": {"alpha": 0.02},
}


_SHARED = {}


def shared_solver(settings, **options):
    """A `new_solver(settings, **options)` (the scheme of `time.scheme`), built once per
    session for settings that differ only in what a restart may change (`can_restart_as`:
    numbers, models, the integrator, t_end), and `restart`ed as a new solver of these settings for every later caller:
    compiling a solver's kernels costs seconds, its steps here milliseconds.  For tests that
    need a new solver's state, not its identity (`tests/test_restart.py` checks that a
    restarted solver runs as a new one of its settings, to the bit): a second call restarts
    the solver the first returned.  A given `motion` object cannot be shared."""
    from tisph.schemes import new_solver
    from tisph.solver_base import RESTART_KEYS

    assert "motion" not in options, "a solver with its own motion object is not shared"
    shape = {k: v for k, v in settings.values.items() if k not in RESTART_KEYS | {"time.t_end"}}
    key = (repr(sorted(shape.items())), repr(settings.probes), str(settings.base_dir),
           tuple(sorted(options.items())))
    for solver in _SHARED.setdefault(key, []):
        if solver.can_restart_as(settings):
            solver.restart(settings)
            return solver
    solver = new_solver(settings, **options)
    _SHARED[key].append(solver)
    return solver


@pytest.fixture(autouse=True)
def shared_run_solvers(monkeypatch):
    """In-process `tisph run`s (tisph.runner) on CPU in f64 take their solver from
    `shared_solver` too, as any test does."""
    from tisph import runner
    from tisph.schemes import new_solver

    def shared_or_new(settings, arch="cpu", precision="f64"):
        if (arch, precision) == backend.current() == ("cpu", "f64"):
            return shared_solver(settings)
        return new_solver(settings, arch=arch, precision=precision)

    monkeypatch.setattr(runner.Run, "new_solver", staticmethod(shared_or_new))


@pytest.fixture
def small_settings():
    def make(**sections):
        return settings_from_dict(merge(SMALL_TANK, sections))
    return make


def recorded_calls(monkeypatch, owner, name: str, keep):
    """`keep(out)` of every call of method `name` of class `owner`, in a list that grows as
    the test runs (the launches of tests/test_stepper.py and tests/test_dfsph_launch.py)."""
    seen = []
    method = getattr(owner, name)

    def recorded(self, *args, **kwargs):
        out = method(self, *args, **kwargs)
        seen.append(keep(out))
        return out

    monkeypatch.setattr(owner, name, recorded)
    return seen


def stepped(solver, n, advance):
    """n steps by step() or by advance() (fewer if the run fails); the solver (tests/test_stepper.py and
    tests/test_dfsph_launch.py compare the two ways)."""
    target = solver.steps + n
    while solver.steps < target:
        if not (solver.advance(max_steps=target - solver.steps) if advance else solver.step()):
            break
    return solver


def advance_to(solver, t_end: float):
    """Step until t >= t_end or the run fails, by `Solver.advance`: several steps a launch
    where it can, as `tisph run` steps (tests/test_stepper.py checks that this is the run of
    `step()` one at a time, to round-off, failures included).  At test sizes a step costs
    about as much as its launches, so a long run takes a fraction of the time."""
    while solver.t < t_end and solver.advance(t_end):
        pass
    return solver


def skip_or_fail(reason: str):
    """Skip a test whose machine lacks something (Vulkan, Xvfb); under CI (`CI=true`, which
    .ci/run's machine has, with everything installed) the lack is a failure, not a skip."""
    if os.environ.get("CI") == "true":
        pytest.fail(f"CI=true, and {reason}")
    pytest.skip(reason)
