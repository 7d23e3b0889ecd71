"""What a picture colours the fluid by, its units and colour map, and the colour range.

- velocity: the speed |v| (m/s), sequential map from 0;
- vorticity: omega (1/s, `vorticity.vorticity`), diverging map on [-limit, +limit].

The automatic range is the 99th percentile of |value| over the fluid, rounded up
to a "nice" number (1, 1.5, 2, 2.5, 3, 4, 5, 6, 8 times a power of ten), so a
few splashing particles do not wash out the rest and the colour bar has round ends.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import colormaps
from .vorticity import vorticity

PERCENTILE = 99.0
NICE = (1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0)
FLOOR = 1e-3  # smallest automatic limit (a fluid at rest would otherwise give a zero range)


@dataclass(frozen=True)
class Quantity:
    name: str
    label: str
    unit: str
    table: np.ndarray
    signed: bool

    def range(self, limit: float) -> tuple[float, float]:
        return colormaps.symmetric_range(limit) if self.signed else (0.0, limit)


QUANTITIES = {
    "velocity": Quantity("velocity", "speed |v|", "m/s", colormaps.SEQUENTIAL, signed=False),
    "vorticity": Quantity("vorticity", "vorticity", "1/s", colormaps.DIVERGING, signed=True),
}


def fluid_values(name: str, state) -> np.ndarray:
    """The quantity at each fluid particle of a `FlowState` (in the order of `state.fluid`), computed once."""
    if name not in state.cache:
        f = state.fluid
        if name == "velocity":
            state.cache[name] = np.hypot(state.v[f, 0], state.v[f, 1])
        else:
            state.cache[name] = vorticity(state.x[f], state.v[f], state.rho[f], state.mass, state.h, state.kernel)
    return state.cache[name]


def nice_ceiling(x: float) -> float:
    """The smallest nice number >= x (x > 0)."""
    x = max(float(x), FLOOR)
    power = 10.0 ** math.floor(math.log10(x))
    return next(n * power for n in NICE if n * power >= x * (1 - 1e-12))


def auto_limit(*value_sets: np.ndarray) -> float:
    """One limit for all the given value sets (a comparison shares it)."""
    values = np.concatenate([np.abs(np.asarray(v, dtype=np.float64)).ravel() for v in value_sets])
    values = values[np.isfinite(values)]
    return nice_ceiling(np.percentile(values, PERCENTILE) if len(values) else 0.0)
