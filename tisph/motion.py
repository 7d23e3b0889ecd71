"""Prescribed horizontal tank motion S(t): world x = tank-frame x + S(t)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .config import ConfigError, Settings


class Motion:
    """No motion: S(t) = 0."""

    def position(self, t: float) -> float:
        return 0.0

    def velocity(self, t: float) -> float:
        return 0.0

    def extent(self, t_end: float) -> tuple[float, float]:
        """(min S, max S) over [0, t_end], for sizing the neighbour grid."""
        return 0.0, 0.0

    def launch_form(self, t: float):
        """(moving, amplitude, omega, phase) such that S = amplitude cos(omega t' + phase) from t
        on, by which a fused launch (`stepping.stepper`) computes the motion in a kernel, or None:
        the solver then steps from Python.  A subclass that moves otherwise (overrides
        `position` or `velocity`) gets None unless it says how."""
        return (0, 0.0, 0.0, 0.0) if _moves_as(self, Motion) else None


class Sinusoid(Motion):
    """S(t) = A cos(2 pi t / T), the thesis' convention: the tank starts at rest at x = A."""

    def __init__(self, amplitude: float, period: float):
        self.amplitude, self.period = amplitude, period
        self.omega = 2.0 * math.pi / period

    def position(self, t: float) -> float:
        return self.amplitude * math.cos(self.omega * t)

    def velocity(self, t: float) -> float:
        return -self.amplitude * self.omega * math.sin(self.omega * t)

    def extent(self, t_end: float) -> tuple[float, float]:
        return -self.amplitude, self.amplitude

    def launch_form(self, t: float):
        return (1, self.amplitude, self.omega, 0.0) if _moves_as(self, Sinusoid) else None


class Table(Motion):
    """Piecewise-linear S(t) through (t, x) rows, as DualSPHysics' mvpredef.

    Before the first row and after the last, the tank rests at the end positions.
    The velocity is the slope of the current segment.
    """

    def __init__(self, t: np.ndarray, x: np.ndarray):
        self.t, self.x = np.asarray(t, float), np.asarray(x, float)

    def position(self, t: float) -> float:
        return float(np.interp(t, self.t, self.x))

    def velocity(self, t: float) -> float:
        if t < self.t[0] or t >= self.t[-1]:
            return 0.0
        i = int(np.searchsorted(self.t, t, side="right")) - 1
        return float((self.x[i + 1] - self.x[i]) / (self.t[i + 1] - self.t[i]))

    def extent(self, t_end: float) -> tuple[float, float]:
        return float(self.x.min()), float(self.x.max())

    @classmethod
    def read(cls, path: Path) -> "Table":
        """Read `t, x` rows (comma, semicolon or blank separated; '#' comments)."""
        key = "motion.file"
        try:
            lines = path.read_text().splitlines()
        except OSError:
            raise ConfigError(f"{key} = {str(path)!r}: cannot read the motion file") from None
        rows = []
        for n, line in enumerate(lines, 1):
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            parts = line.replace(",", " ").replace(";", " ").split()
            try:
                values = [float(p) for p in parts]
            except ValueError:
                if not rows and n == 1:
                    continue  # a header row
                raise ConfigError(f"{key} = {str(path)!r}: line {n} is not numeric: {line!r}") from None
            if len(values) < 2 or not all(map(math.isfinite, values[:2])):
                raise ConfigError(f"{key} = {str(path)!r}: line {n} needs two finite numbers t, x")
            rows.append(values[:2])
        if len(rows) < 2:
            raise ConfigError(f"{key} = {str(path)!r}: needs at least two (t, x) rows")
        data = np.array(rows)
        if np.any(np.diff(data[:, 0]) <= 0):
            raise ConfigError(f"{key} = {str(path)!r}: times must increase strictly from row to row")
        return cls(data[:, 0], data[:, 1])


def _moves_as(motion: Motion, cls: type) -> bool:
    """Whether `motion`'s S(t) and dS/dt are `cls`'s own."""
    kind = type(motion)
    return kind.position is cls.position and kind.velocity is cls.velocity


def motion_from_settings(s: Settings) -> Motion:
    kind = s["motion.type"]
    if kind == "sinusoid":
        return Sinusoid(s["motion.amplitude"], s["motion.period"])
    if kind == "file":
        path = Path(s["motion.file"])
        return Table.read(path if path.is_absolute() else s.base_dir / path)
    return Motion()
