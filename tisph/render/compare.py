"""Runs side by side on one colour scale (`tisph compare A B [C ...] --at T`), as the thesis' Figs. 4.4, 4.5.

Each argument is a scene file (run here from t = 0 to the first step at or past
T, nothing written) or a finished run's directory (its `snapshots.h5`: the
snapshot nearest T).  Every panel shares one view box (the union of the tanks'
boxes, so one metre is the same width in each) and one colour range (the
automatic limit over all panels together, or `--color-max`).
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from ..config import ConfigError, Settings, load_settings
from ..models import Models
from ..snapshots import SNAPSHOTS, SnapshotError, read_snapshot_near
from .quantities import QUANTITIES, auto_limit, fluid_values
from .state import FlowState


T_END_MIN = 1e-6  # s: time.t_end must be > 0, and --at 0 is a fair question


@dataclass
class Source:
    """One side of a comparison: a scene to run, or a snapshot already read."""
    arg: str
    settings: Settings | None = None
    snapshot: tuple | None = None  # (file attrs, snapshot attrs, arrays, path)


def resolve(arg: str, at: float, overrides: dict) -> Source:
    """Check one argument without computing anything: a run directory's snapshot, or a scene's settings."""
    path = Path(arg)
    if path.is_dir():
        h5 = path / SNAPSHOTS
        if not h5.exists():
            part = " (the run is still going or was killed)" if (path / (SNAPSHOTS + ".part")).exists() else ""
            raise ConfigError(f"{arg}: a directory without {SNAPSHOTS}{part}; give a finished run or a scene file")
        try:
            return Source(arg, snapshot=(*read_snapshot_near(h5, at), h5))
        except SnapshotError as e:
            raise ConfigError(str(e)) from None
    return Source(arg, settings=load_settings(path, {**overrides, "time.t_end": max(at, T_END_MIN)}))


def state_of(source: Source, at: float, arch: str, precision: str, progress_stream=sys.stderr) -> FlowState:
    """The flow of one source at (or next after) `at`; a scene is run here, headless, nothing written."""
    if source.snapshot is not None:
        file_attrs, snap_attrs, arrays, h5 = source.snapshot
        return FlowState.from_snapshot(file_attrs, snap_attrs, arrays, h5)
    from ..motion import motion_from_settings
    from ..runner import EPS, Progress
    from ..schemes import new_solver

    motion_from_settings(source.settings)  # a bad motion file is an input error: before the solver is built
    solver = new_solver(source.settings, arch=arch, precision=precision)
    progress = Progress(at, progress_stream)
    while solver.t < at - EPS * max(at, 1.0):
        if not solver.step():
            raise RunFailed(f"{source.arg}: the run went {solver.status}: {solver.reason}")
        progress.update(solver.t, solver.steps)
    progress.close()
    return FlowState.from_solver(solver)


class RunFailed(RuntimeError):
    """A scene of a comparison went unstable before the requested time."""


def shared_view(states: list[FlowState]) -> None:
    view = states[0].view
    for s in states[1:]:
        view = view.union(s.view)
    for s in states:
        s.view = view


def label_models(states: list[FlowState]) -> None:
    """Name in each panel's subtitle the model words in which the panels differ (runs of one
    scene with no model, SPS and the mixing length look alike in their titles)."""
    keys = [k for k in Models.KEYS if len({s.models.get(k) for s in states}) > 1]
    if keys:
        for s in states:
            s.subtitle += "; " + ", ".join(f"{k.split('.', 1)[1]} {s.models.get(k, '?')}" for k in keys)


def colour_range(states: list[FlowState], quantity: str, color_max: float | None) -> tuple[float, float]:
    limit = color_max if color_max is not None else auto_limit(*(fluid_values(quantity, s) for s in states))
    return QUANTITIES[quantity].range(limit)
