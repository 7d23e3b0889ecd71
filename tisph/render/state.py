"""One moment of a run, as the pictures need it: particles, time, the constants the vorticity sum needs.

Built from a live `Solver` (frames of `tisph run --render`, `tisph compare SCENE`)
or from a snapshot of a finished run (`tisph compare RUN_DIR`).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..config import PARAM_BY_KEY, Settings
from ..models import Models
from ..scene import FLUID
from .view import View, lattice_spacing, motion_range


@dataclass
class FlowState:
    x: np.ndarray  # (N, 2) world positions, m
    v: np.ndarray  # (N, 2) m/s
    rho: np.ndarray  # (N,) kg/m^3
    kind: np.ndarray  # (N,) 0 fluid, 1 wall, 2 baffle, -1 excluded
    t: float  # s
    dp: float  # particle spacing, m
    mass: float  # fluid particle mass, kg per metre of depth
    h: float  # smoothing length, m
    kernel: str
    title: str  # the scene name
    subtitle: str  # the scene description
    view: View
    models: dict = field(default_factory=dict)  # the run's model words, by settings key (`Models.KEYS`)
    cache: dict = field(default_factory=dict, repr=False)  # quantities computed once per state

    @property
    def fluid(self) -> np.ndarray:
        return self.kind == FLUID

    @classmethod
    def from_solver(cls, solver, view: View | None = None) -> "FlowState":
        s = solver.settings
        d = solver.snapshot_fields()
        return cls(d["x"], d["v"], d["rho"], d["kind"], solver.t, s.dp, solver.initial.mass(s["physics.rho0"]), s.h,
                   s["physics.kernel"], s["scene.name"], s["scene.description"], view or View.for_tank(s),
                   {k: s[k] for k in Models.KEYS})

    @classmethod
    def from_snapshot(cls, file_attrs: dict, snap_attrs: dict, arrays: dict, source: Path,
                      view: View | None = None) -> "FlowState":
        """A snapshot as written by `tisph.snapshots.SnapshotWriter` (its file's attrs hold the settings)."""
        settings = settings_from_snapshot(file_attrs, source)
        v = settings.values
        dx, dz = lattice_spacing(settings)
        return cls(arrays["x"], arrays["v"], arrays["rho"], arrays["kind"], float(snap_attrs["t"]), settings.dp,
                   v["physics.rho0"] * dx * dz, settings.h, v["physics.kernel"], v["scene.name"],
                   v["scene.description"],
                   view or View.for_tank(settings, motion_range(settings, (snap_attrs["tank_x"],) * 2)),
                   {k: v[k] for k in Models.KEYS})


def settings_from_snapshot(file_attrs: dict, source: Path) -> Settings:
    """The run's settings from a snapshot file's `settings` attribute (defaults fill keys added since)."""
    values = {p.key: p.default for p in PARAM_BY_KEY.values()}
    values.update(json.loads(file_attrs["settings"]))
    return Settings(values, [], str(source), source.parent, str(file_attrs.get("scene", "")))
