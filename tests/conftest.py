"""Shared test set-up: Taichi on CPU in f64, and small scenes built from dicts."""
import copy
from pathlib import Path

import pytest

from tisph import backend
from tisph.config import settings_from_dict

ROOT = Path(__file__).resolve().parent.parent
SCENES = ROOT / "scenes"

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
    """A `Solver(settings, **options)`, built once per session for equal settings and options
    and `restart`ed for every later caller: compiling a solver's kernels costs seconds, its
    steps here milliseconds.  For tests that need a new solver's state, not its identity
    (`tests/test_restart.py` checks that a restarted solver runs as a new one, to the bit);
    a given `motion` object cannot be shared."""
    from tisph.solver import Solver

    assert "motion" not in options, "a solver with its own motion object is not shared"
    key = (repr(sorted(settings.values.items())), repr(settings.probes), str(settings.base_dir),
           tuple(sorted(options.items())))
    solver = _SHARED.get(key)
    if solver is None:
        solver = _SHARED[key] = Solver(settings, **options)
    else:
        solver.restart()
    return solver


@pytest.fixture
def small_settings():
    def make(**sections):
        return settings_from_dict(merge(SMALL_TANK, sections))
    return make


def skip_or_fail(reason: str):
    """Skip a test whose machine lacks something (Vulkan, Xvfb); under CI (`CI=true`, which
    .ci/run's machine has, with everything installed) the lack is a failure, not a skip."""
    import os

    if os.environ.get("CI") == "true":
        pytest.fail(f"CI=true, and {reason}")
    pytest.skip(reason)
