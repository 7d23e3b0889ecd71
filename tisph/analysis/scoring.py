"""Error figures of a probe series against a reference series.

A run's probe series and its reference are brought onto common times (a uniform
grid over the times both cover, inside the scoring window) by linear
interpolation, then compared:

- `rms`: root mean square of the difference, in the probe's unit;
- `peak`: largest absolute difference, in the probe's unit;
- `ks`: the two-sample Kolmogorov-Smirnov statistic of the two sets of values,
  sup_x |F_a(x) - F_b(x)| of their empirical distribution functions: the figure the
  thesis used to compare wave-height series (SPEC section 8).  It compares
  distributions of values only, so it is blind to phase: a sine shifted by any
  fraction of its period over whole periods scores about 0;
- `rms_rel`: `rms` divided by the reference's largest |value| in the window;
- `corr`: Pearson correlation of the two series.

References (`Reference`): the linear potential-flow solution at the probe
(`linear_reference`, valid while the wave is small: `linear_window`), another
run's probes.csv or any CSV with a `t` column (`csv_reference`), or an array.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import ConfigError, Probe, Settings

# The linear reference holds while the first mode's steepness k_1 |eta| stays small. Variation 1
# was validated against it for t in [0, 2] s (tests/test_sloshing_linear.py), where k_1 |eta| reaches
# 0.167; the window ends where the linear wave at either wall first exceeds this steepness:
# t = 2.41 s for variation 1, 3.01 s for variation 2.
LINEAR_MAX_STEEPNESS = 0.17


@dataclass(frozen=True)
class Score:
    rms: float
    peak: float
    ks: float
    rms_rel: float
    corr: float
    n: int  # common times compared
    t_min: float
    t_max: float

    def as_row(self) -> dict:
        return {"rms": self.rms, "rms_rel": self.rms_rel, "peak": self.peak, "ks": self.ks,
                "corr": self.corr, "score_t_min": self.t_min, "score_t_max": self.t_max}

    @classmethod
    def empty(cls) -> "Score":
        nan = float("nan")
        return cls(nan, nan, nan, nan, nan, 0, nan, nan)


METRICS = ("rms", "rms_rel", "peak", "ks")


# -- the figures --------------------------------------------------------------
def rms_error(a, b) -> float:
    """Root mean square of a - b."""
    d = np.asarray(a, float) - np.asarray(b, float)
    return float(np.sqrt(np.mean(d * d))) if d.size else float("nan")


def peak_error(a, b) -> float:
    """Largest |a - b|."""
    d = np.asarray(a, float) - np.asarray(b, float)
    return float(np.max(np.abs(d))) if d.size else float("nan")


def ks_statistic(a, b) -> float:
    """Two-sample Kolmogorov-Smirnov statistic D = sup_x |F_a(x) - F_b(x)| (empirical CDFs).

    The supremum is reached at one of the sample values, so both CDFs are evaluated
    (right-continuous) at every value of the pooled sample.
    """
    a = np.sort(np.asarray(a, float).ravel())
    b = np.sort(np.asarray(b, float).ravel())
    if a.size == 0 or b.size == 0:
        return float("nan")
    x = np.concatenate([a, b])
    fa = np.searchsorted(a, x, side="right") / a.size
    fb = np.searchsorted(b, x, side="right") / b.size
    return float(np.max(np.abs(fa - fb)))


def correlation(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.size < 2 or np.std(a) == 0 or np.std(b) == 0:
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


# -- references and common times ------------------------------------------------
@dataclass
class Reference:
    """A reference series: sampled (`t`, `y`), or a function of t (`at`), over [t_min, t_max]."""

    label: str
    t: np.ndarray | None = None
    y: np.ndarray | None = None
    at: object = None  # callable t -> values, for analytic references
    t_min: float = 0.0
    t_max: float = math.inf

    def values(self, t: np.ndarray) -> np.ndarray:
        if self.at is not None:
            return np.asarray(self.at(t), float)
        return np.interp(t, self.t, self.y)

    def span(self) -> tuple[float, float]:
        if self.t is None:
            return self.t_min, self.t_max
        return max(self.t_min, float(self.t[0])), min(self.t_max, float(self.t[-1]))


def finite(t, y):
    t, y = np.asarray(t, float), np.asarray(y, float)
    keep = np.isfinite(t) & np.isfinite(y)
    return t[keep], y[keep]


def common_times(t: np.ndarray, ref: Reference, window: tuple[float, float] | None = None) -> np.ndarray:
    """A uniform grid over the times both the series and the reference cover (and the window).

    Its spacing is the coarser of the two series' median spacings, so neither is
    sampled finer than it was written.
    """
    lo, hi = ref.span()
    lo, hi = max(lo, float(t[0])), min(hi, float(t[-1]))
    if window is not None:
        lo, hi = max(lo, window[0]), min(hi, window[1])
    if not hi > lo:
        return np.empty(0)
    steps = [np.median(np.diff(t))] if t.size > 1 else []
    if ref.t is not None and ref.t.size > 1:
        steps.append(np.median(np.diff(ref.t)))
    step = max(steps) if steps and max(steps) > 0 else hi - lo
    return np.linspace(lo, hi, max(2, int(round((hi - lo) / step)) + 1))


def score(t, y, ref: Reference, window: tuple[float, float] | None = None) -> Score:
    """Score the series (t, y) against `ref` on their common times (NaN rows are dropped)."""
    t, y = finite(t, y)
    if t.size < 2:
        return Score.empty()
    order = np.argsort(t, kind="stable")
    t, y = t[order], y[order]
    tc = common_times(t, ref, window)
    if tc.size < 2:
        return Score.empty()
    a, b = np.interp(tc, t, y), ref.values(tc)
    top = float(np.max(np.abs(b)))
    rms = rms_error(a, b)
    return Score(rms, peak_error(a, b), ks_statistic(a, b), rms / top if top > 0 else float("nan"),
                 correlation(a, b), int(tc.size), float(tc[0]), float(tc[-1]))


# -- where references come from ---------------------------------------------------
def read_columns(path: Path, where: str = "") -> dict[str, np.ndarray]:
    """A CSV with a header row, as float columns (blank or non-numeric cells become NaN)."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except FileNotFoundError:
        raise ConfigError(f"{where}{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"{where}{path}: cannot read ({e.__class__.__name__})") from None
    if not rows:
        raise ConfigError(f"{where}{path}: empty file, expected a header row such as t,eta")
    header = [h.strip() for h in rows[0]]

    def num(v: str) -> float:
        try:
            return float(v)
        except ValueError:
            return float("nan")

    cols = {name: np.array([num(r[i]) if i < len(r) else float("nan") for r in rows[1:]], float)
            for i, name in enumerate(header)}
    return cols


def csv_reference(path: Path, column: str, option: str = "--reference") -> Reference:
    """The column `column` of a CSV file with a `t` column (another run's probes.csv works)."""
    cols = read_columns(Path(path), f"{option} ")
    names = ", ".join(cols) or "none"
    if "t" not in cols:
        raise ConfigError(f"{option} {path}: no column 't' (times, s); the file has: {names}")
    if column not in cols:
        raise ConfigError(f"--column {column!r}: not a column of {path}; it has: {names}")
    t, y = finite(cols["t"], cols[column])
    if t.size < 2:
        raise ConfigError(f"{option} {path}: column {column!r} has fewer than 2 numeric rows")
    order = np.argsort(t, kind="stable")
    return Reference(f"{Path(path).name}:{column}", t[order], y[order])


def linear_model(settings: Settings, length: float | None = None, still_level: float | None = None):
    """The linear sloshing solution for a scene (tank as built, where the run reports it)."""
    from .linear_sloshing import LinearSloshing

    s = settings
    return LinearSloshing(length or s["tank.length"], still_level or s["fluid.depth"], s["motion.amplitude"],
                          s["motion.period"], g=s["physics.gravity"])


def linear_unsupported(settings: Settings) -> str:
    """Why the linear reference does not apply to a scene ('' when it does)."""
    s = settings
    if s["motion.type"] != "sinusoid":
        return f"motion.type = {s['motion.type']!r} (it needs 'sinusoid')"
    if s["baffle.enabled"]:
        return "baffle.enabled = true (it has no baffle)"
    if s["fluid.x_min"] > 0 or s.fluid_x_max < s["tank.length"]:
        return "the fluid does not fill the tank's length"
    return ""


def linear_window(model, t_end: float, max_steepness: float = LINEAR_MAX_STEEPNESS) -> float:
    """End of the linear reference's trustworthy window: where k_1 |eta| at a wall first exceeds the limit."""
    k1 = math.pi / float(model.length)
    t = np.arange(0.0, t_end + 1e-3, 1e-3)
    eta = np.maximum(np.abs(model.elevation(0.0, t)), np.abs(model.elevation(float(model.length), t)))
    over = np.nonzero(k1 * eta > max_steepness)[0]
    return float(t[over[0]]) if over.size else float(t_end)


def linear_reference(settings: Settings, probe: Probe, t_end: float, length: float | None = None,
                     still_level: float | None = None) -> Reference:
    """The linear solution at `probe` (elevation in m, or gauge pressure in Pa) over its window."""
    model = linear_model(settings, length, still_level)
    if probe.type == "elevation":
        def at(t, x=probe.x):
            return model.elevation(x, t)
    else:
        if probe.z > float(model.depth):
            raise ConfigError(f"--column {probe.name!r}: the pressure probe sits above the still level "
                              f"(z = {probe.z:g} m); the linear reference holds below it only")
        rho0 = settings["physics.rho0"]

        def at(t, x=probe.x, z=probe.z):
            return model.pressure(x, z, t, rho=rho0)
    return Reference(f"linear ({probe.name})", at=at, t_min=0.0, t_max=linear_window(model, t_end))


def parse_window(text: str, option: str = "--window") -> tuple[float, float]:
    """'T0,T1' in seconds, T0 < T1."""
    parts = text.split(",")
    try:
        lo, hi = (float(p) for p in parts)
    except ValueError:
        raise ConfigError(f"{option} {text!r}: expected T0,T1 in seconds, e.g. 0,2") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi):
        raise ConfigError(f"{option} {text!r}: need 0 <= T0 < T1")
    return lo, hi


def pareto_front(cost, error) -> list[int]:
    """Indices of the points no other point beats on both cost and error (NaN points never count).

    Sorted by cost; a point is on the front when its error is below every cheaper point's.
    """
    pts = [(c, e, i) for i, (c, e) in enumerate(zip(cost, error)) if math.isfinite(c) and math.isfinite(e)]
    front, best = [], math.inf
    for c, e, i in sorted(pts):
        if e < best:
            front.append(i)
            best = e
    return front
