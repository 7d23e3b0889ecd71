"""Initial particles for a scene: fluid block, tank walls and baffle (tank frame).

Lattice conventions (dynamic boundary particles, Crespo et al. 2007):
- one lattice of dx x dz cells, with the origin at the tank's inner bottom-left
  corner, holds every particle at a cell centre, walls included, so a fluid
  particle next to a wall sees the wall exactly where it would see more fluid
  (a wall offset from the fluid lattice by a fraction of dp pulls the fluid
  towards it and drives a spurious sloshing mode);
- dx = L / round(L / dp) and dz = depth / round(depth / dp): the tank length and
  the water depth are exact at every resolution (the cells differ from dp by
  under half a cell over the length, e.g. dx = 1.0012 dp for the thesis tank at
  dp = 0.008), and the particle mass is rho0 dx dz;
- each wall has `boundary.layers` rows of particles at (k + 1/2) dx or dz outside
  the inner face (bottom at z = 0, sides at x = 0 and x = L, lid at the tank
  height rounded to whole dz);
- the fluid block fills whole cells between x_min and x_max (rounded to the
  lattice) up to the depth: the still level;
- the baffle is a block of boundary particles centred on its x (by default the
  tank centre), and fluid particles closer than a cell to it are removed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .models import Eos, eos
from .config import Settings

FLUID, WALL, BAFFLE = 0, 1, 2


@dataclass
class InitialParticles:
    x: np.ndarray  # (N, 2) tank-frame positions, boundary particles first
    kind: np.ndarray  # (N,) FLUID, WALL or BAFFLE
    rho: np.ndarray  # (N,) hydrostatic initial density
    still_level: float  # z of the still free surface
    length: float  # inner tank length
    height: float  # inner tank height as built (whole cells of dz)
    dx: float  # lattice spacing along x
    dz: float  # lattice spacing along z

    def mass(self, rho0: float) -> float:
        """Fluid particle mass rho0 dx dz (per unit depth, 2-D)."""
        return rho0 * self.dx * self.dz

    @property
    def n_boundary(self) -> int:
        return int(np.count_nonzero(self.kind != FLUID))

    @property
    def n_fluid(self) -> int:
        return int(np.count_nonzero(self.kind == FLUID))


def cells(length: float, dp: float) -> int:
    """Whole cells of size dp nearest to a length (at least one)."""
    return max(1, int(math.floor(length / dp + 0.5)))


def _grid(xs: np.ndarray, zs: np.ndarray) -> np.ndarray:
    gx, gz = np.meshgrid(xs, zs, indexing="xy")
    return np.column_stack([gx.ravel(), gz.ravel()])


def tank_walls(n_x: int, n_z: int, dx: float, dz: float, layers: int, lid: bool,
               periodic_x: bool = False) -> np.ndarray:
    """Boundary particles of a tank n_x by n_z cells; bottom (and lid) rows span the corners.

    With a periodic x there are no side walls and the rows span exactly [0, n_x dx).
    """
    row_x = (np.arange(0 if periodic_x else -layers, n_x + (0 if periodic_x else layers)) + 0.5) * dx
    side_z = (np.arange(n_z) + 0.5) * dz
    out_x, out_z = (np.arange(layers) + 0.5) * dx, (np.arange(layers) + 0.5) * dz
    parts = [_grid(row_x, -out_z)]
    if not periodic_x:
        parts += [_grid(-out_x, side_z), _grid(n_x * dx + out_x, side_z)]
    if lid:
        parts.append(_grid(row_x, n_z * dz + out_z))
    return np.concatenate(parts)


def baffle_block(x_centre: float, height: float, thickness: float, dx: float, dz: float):
    """Baffle particles, and the half-width and height of the region fluid must avoid."""
    nx, nz = cells(thickness, dx), cells(height, dz)
    xs = x_centre + (np.arange(nx) - 0.5 * (nx - 1)) * dx
    zs = (np.arange(nz) + 0.5) * dz
    return _grid(xs, zs), 0.5 * (nx + 1) * dx, (nz + 0.5) * dz


def build_particles(s: Settings) -> InitialParticles:
    v = s.values
    length = v["tank.length"]
    n_x = cells(length, s.dp)
    n_rows = cells(v["fluid.depth"], s.dp)
    dx, dz = length / n_x, v["fluid.depth"] / n_rows
    n_z = cells(v["tank.height"], dz)
    walls = tank_walls(n_x, n_z, dx, dz, v["boundary.layers"], v["tank.lid"], v["domain.periodic_x"])
    i0 = int(math.floor(v["fluid.x_min"] / dx + 0.5))
    i1 = min(n_x, int(math.floor(s.fluid_x_max / dx + 0.5)))
    fluid = _grid((np.arange(i0, i1) + 0.5) * dx, (np.arange(n_rows) + 0.5) * dz)
    baffle = np.zeros((0, 2))
    if v["baffle.enabled"]:
        bx = s.baffle_x
        baffle, half, top = baffle_block(bx, v["baffle.height"], v["baffle.thickness"], dx, dz)
        clear = (np.abs(fluid[:, 0] - bx) >= half - 1e-9 * dx) | (fluid[:, 1] >= top - 1e-9 * dz)
        fluid = fluid[clear]
    x = np.concatenate([walls, baffle, fluid])
    kind = np.concatenate([np.full(len(walls), WALL), np.full(len(baffle), BAFFLE),
                           np.full(len(fluid), FLUID)]).astype(np.int32)
    still_level = n_rows * dz
    rho = hydrostatic_density(s, x, kind, still_level)
    return InitialParticles(x, kind, rho, still_level, length, n_z * dz, dx, dz)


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
    rho = eos.density_for_pressure(Eos(v["physics.eos"]), p, v["physics.rho0"], s.c0, v["physics.gamma"])
    return np.maximum(rho, v["physics.rho0"])
