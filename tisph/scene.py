"""Initial particles for a scene: fluid block, tank walls and baffle (tank frame).

Lattice conventions (dynamic boundary particles, Crespo et al. 2007):
- one lattice of dp x dp cells, with the origin at the tank's inner bottom-left
  corner, holds every particle at a cell centre, walls included, so a fluid
  particle next to a wall sees the wall exactly where it would see more fluid
  (a wall offset from the fluid lattice by a fraction of dp pulls the fluid
  towards it and drives a spurious sloshing mode);
- the tank is therefore a whole number of cells long and high: L is rounded to
  the nearest multiple of dp (as DualSPHysics' GenCase does when it fills a box
  on its dp lattice); `InitialParticles.length` is the length used;
- each wall has `boundary.layers` rows of particles at (k + 1/2) dp outside the
  inner face (bottom at z = 0, sides at x = 0 and x = L, lid at z = H);
- the fluid block fills whole cells between x_min and x_max (rounded to the
  lattice), up to the depth rounded to whole cells: the still level;
- the baffle is a block of boundary particles centred on its x (by default the
  centre of the tank as built), and fluid particles closer than dp to it are
  removed.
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
    length: float  # inner tank length as built (a whole number of dp)
    height: float  # inner tank height as built

    @property
    def n_boundary(self) -> int:
        return int(np.count_nonzero(self.kind != FLUID))

    @property
    def n_fluid(self) -> int:
        return int(np.count_nonzero(self.kind == FLUID))


def cells(length: float, dp: float) -> int:
    """Whole dp cells nearest to a length (at least one)."""
    return max(1, int(math.floor(length / dp + 0.5)))


def _grid(xs: np.ndarray, zs: np.ndarray) -> np.ndarray:
    gx, gz = np.meshgrid(xs, zs, indexing="xy")
    return np.column_stack([gx.ravel(), gz.ravel()])


def tank_walls(n_x: int, n_z: int, dp: float, layers: int, lid: bool) -> np.ndarray:
    """Boundary particles of a tank n_x cells long and n_z high; bottom (and lid) rows span the corners."""
    row_x = (np.arange(-layers, n_x + layers) + 0.5) * dp
    outside = (np.arange(layers) + 0.5) * dp
    side_z = (np.arange(n_z) + 0.5) * dp
    parts = [_grid(row_x, -outside), _grid(-outside, side_z), _grid(n_x * dp + outside, side_z)]
    if lid:
        parts.append(_grid(row_x, n_z * dp + outside))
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
    n_x, n_z = cells(v["tank.length"], dp), cells(v["tank.height"], dp)
    walls = tank_walls(n_x, n_z, dp, v["boundary.layers"], v["tank.lid"])
    n_rows = cells(v["fluid.depth"], dp)
    still_level = n_rows * dp
    i0 = int(math.floor(v["fluid.x_min"] / dp + 0.5))
    i1 = min(n_x, int(math.floor(s.fluid_x_max / dp + 0.5)))
    fluid = _grid((np.arange(i0, i1) + 0.5) * dp, (np.arange(n_rows) + 0.5) * dp)
    baffle = np.zeros((0, 2))
    if v["baffle.enabled"]:
        bx = 0.5 * n_x * dp if v["baffle.x"] < 0 else v["baffle.x"]
        baffle, half, top = baffle_block(bx, v["baffle.height"], v["baffle.thickness"], dp)
        clear = (np.abs(fluid[:, 0] - bx) >= half - 1e-9 * dp) | (fluid[:, 1] >= top - 1e-9 * dp)
        fluid = fluid[clear]
    x = np.concatenate([walls, baffle, fluid])
    kind = np.concatenate([np.full(len(walls), WALL), np.full(len(baffle), BAFFLE),
                           np.full(len(fluid), FLUID)]).astype(np.int32)
    rho = hydrostatic_density(s, x, kind, still_level)
    return InitialParticles(x, kind, rho, still_level, n_x * dp, n_z * dp)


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
