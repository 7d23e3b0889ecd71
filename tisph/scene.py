"""Initial particles for a scene: fluid block, tank walls and baffle (tank frame).

Lattice conventions (dynamic boundary particles, Crespo et al. 2007):
- fluid particles sit at the centres of dp x dp cells filling the block, so the
  block holds exactly its volume and the still level is a whole number of dp;
  columns are centred in [x_min, x_max] so a centred block is mirror-symmetric;
- each wall has `boundary.layers` rows of particles at (k + 1/2) dp outside the
  inner face (bottom at z = 0, sides at x = 0 and x = L, lid at z = H);
- the baffle is a block of boundary particles centred on its x, and fluid
  particles closer than dp to it are removed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import eos
from .config import Settings

FLUID, WALL, BAFFLE = 0, 1, 2


@dataclass
class InitialParticles:
    x: np.ndarray  # (N, 2) tank-frame positions, boundary particles first
    kind: np.ndarray  # (N,) FLUID, WALL or BAFFLE
    rho: np.ndarray  # (N,) hydrostatic initial density
    still_level: float  # z of the still free surface (a whole number of dp)

    @property
    def n_boundary(self) -> int:
        return int(np.count_nonzero(self.kind != FLUID))

    @property
    def n_fluid(self) -> int:
        return int(np.count_nonzero(self.kind == FLUID))


def _centred(lo: float, hi: float, dp: float) -> np.ndarray:
    """Cell centres of the whole dp cells that fit in [lo, hi], centred there."""
    n = int(math.floor((hi - lo) / dp + 1e-9))
    offset = 0.5 * ((hi - lo) - n * dp)
    return lo + offset + (np.arange(n) + 0.5) * dp


def _grid(xs: np.ndarray, zs: np.ndarray) -> np.ndarray:
    gx, gz = np.meshgrid(xs, zs, indexing="xy")
    return np.column_stack([gx.ravel(), gz.ravel()])


def tank_walls(length: float, height: float, dp: float, layers: int, lid: bool) -> np.ndarray:
    """Boundary particles of the tank: bottom (and lid) rows span the corners."""
    outer = layers * dp
    row_x = _centred(-outer, length + outer, dp)
    rows_below = -(np.arange(layers) + 0.5) * dp
    parts = [_grid(row_x, rows_below)]
    side_z = (np.arange(int(math.floor(height / dp + 1e-9))) + 0.5) * dp
    cols = (np.arange(layers) + 0.5) * dp
    parts.append(_grid(-cols, side_z))
    parts.append(_grid(length + cols, side_z))
    if lid:
        parts.append(_grid(row_x, height + (np.arange(layers) + 0.5) * dp))
    return np.concatenate(parts)


def baffle_block(x_centre: float, height: float, thickness: float, dp: float) -> tuple[np.ndarray, float, float]:
    """Baffle particles, and the half-width and height of the region fluid must avoid."""
    nx = max(1, int(round(thickness / dp)))
    nz = max(1, int(round(height / dp)))
    xs = x_centre + (np.arange(nx) - 0.5 * (nx - 1)) * dp
    zs = (np.arange(nz) + 0.5) * dp
    return _grid(xs, zs), 0.5 * nx * dp + 0.5 * dp, nz * dp + 0.5 * dp


def build_particles(s: Settings) -> InitialParticles:
    dp = s.dp
    v = s.values
    walls = tank_walls(v["tank.length"], v["tank.height"], dp, v["boundary.layers"], v["tank.lid"])
    n_rows = int(math.floor(v["fluid.depth"] / dp + 0.5))
    still_level = n_rows * dp
    fluid = _grid(_centred(v["fluid.x_min"], s.fluid_x_max, dp), (np.arange(n_rows) + 0.5) * dp)
    baffle = np.zeros((0, 2))
    if v["baffle.enabled"]:
        baffle, half, top = baffle_block(s.baffle_x, v["baffle.height"], v["baffle.thickness"], dp)
        clear = (np.abs(fluid[:, 0] - s.baffle_x) >= half - 1e-9 * dp) | (fluid[:, 1] >= top - 1e-9 * dp)
        fluid = fluid[clear]
    x = np.concatenate([walls, baffle, fluid])
    kind = np.concatenate([np.full(len(walls), WALL), np.full(len(baffle), BAFFLE),
                           np.full(len(fluid), FLUID)]).astype(np.int32)
    rho = hydrostatic_density(s, x, kind, still_level)
    return InitialParticles(x, kind, rho, still_level)


def hydrostatic_density(s: Settings, x: np.ndarray, kind: np.ndarray, still_level: float) -> np.ndarray:
    """rho from p = rho0 g (still_level - z), through the inverse EOS.

    Boundary particles under the fluid block get the same, so the walls hold the
    column from the first step; boundary density never falls below rho0.
    """
    v = s.values
    depth = np.clip(still_level - x[:, 1], 0.0, None)
    reach = v["boundary.layers"] * s.dp
    beside = (x[:, 0] >= v["fluid.x_min"] - reach) & (x[:, 0] <= s.fluid_x_max + reach)
    depth = np.where((kind == FLUID) | beside, depth, 0.0)
    p = v["physics.rho0"] * v["physics.gravity"] * depth
    rho = eos.density_for_pressure(eos.BY_NAME[v["physics.eos"]], p, v["physics.rho0"], s.c0, v["physics.gamma"])
    return np.maximum(rho, v["physics.rho0"])
