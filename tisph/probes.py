"""Probes that move with the tank (SPEC section 7).

- elevation: along a vertical line at a tank-frame x, the kernel-interpolated
  fluid fraction phi(z) = sum_b (m_b / rho_b) W(|x - x_b|) is sampled every
  dp/4; the free surface is the highest height where phi falls through 0.5
  (linear interpolation between samples).  Reported as the elevation above the
  still level, in m.  A lone droplet has phi < 0.5 at its centre (Wendland,
  h = 1.3 dp: phi = 0.33), so spray does not count as surface.
- elevation, method "max_particle" (the thesis' Algorithm 1, for comparison): the
  highest fluid particle within dp of the probe's x (tank frame) among those
  whose density says they are near the surface (rho - rho0 < rho0 g 2 dp / c0^2,
  i.e. hydrostatically within two particle layers of it), plus dp/2; the window
  doubles up to 8 dp when it finds none (NaN beyond).  Noisy at low resolution, as the thesis
  notes: the answer moves in steps of the particles' positions.
- pressure: the Shepard-normalised interpolation sum_b P_b W V_b / sum_b W V_b
  over fluid neighbours of a tank-frame point, in Pa; 0 where no fluid is near
  (sum W V < 0.1), i.e. the gauge pressure of air.
"""

import numpy as np
import taichi as ti
from taichi.lang.util import to_numpy_type

from .models import kernels
from .config import Probe
from .scene import FLUID

SURFACE_FRACTION = 0.5
DRY_FRACTION = 0.1


@ti.data_oriented
class ProbeSet:
    def __init__(self, ps, grid, prm, probes: list[Probe], tank_height: float, dp: float, still_level: float,
                 real, serial: bool = False):
        self.ps, self.grid, self.prm = ps, grid, prm
        self.serial = serial
        self.probes = probes
        self.still_level = still_level
        self.dz = 0.25 * dp
        points, self.slices = [], []
        for p in probes:
            begin = len(points)
            if p.type == "elevation" and p.method == "max_particle":
                pass  # measured from the particles directly, no sample column
            elif p.type == "elevation":
                zs = np.arange(0.0, tank_height + 0.5 * self.dz, self.dz)
                points.extend((p.x, z) for z in zs)
            else:
                points.append((p.x, p.z))
            self.slices.append(slice(begin, len(points)))
        self.n_points = max(len(points), 1)
        self.points = ti.Vector.field(2, real, self.n_points)
        # each point's kernel-weighted fluid volume and pressure x volume, written by `_sample`
        # straight into this array: a field's to_numpy costs ~0.12 ms a call on CPU, the sample
        # 0.04 (`tisph bench`, DFSPH at dp 0.02: probes 0.76 ms a call with two, 0.09 with this)
        self.sums = np.zeros((self.n_points, 2), dtype=np.dtype(to_numpy_type(real)))
        self.dp = dp
        self.z_top = ti.field(real, ())
        if points:
            self.points.from_numpy(np.array(points, dtype=np.dtype(to_numpy_type(real))))

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.probes]

    @ti.kernel
    def _sample(self, models: ti.template(), shift: float, sums: ti.types.ndarray()):
        h, m = self.prm.h[None], self.prm.m[None]
        ti.loop_config(serialize=self.serial)
        for k in range(self.n_points):
            x = self.points[k] + ti.Vector([shift, 0.0])
            vol, pvol = 0.0, 0.0
            ix, iz = self.grid.cell_xz(x)
            if self.grid.inside(ix, iz):
                for dz, k in ti.static(ti.ndrange((-1, 2), self.grid.segments)):
                    b0, b1, image = self.grid.row_segment(ix, iz + dz, k)
                    for b in range(b0, b1):
                        r = self.grid.separation(x, self.ps.state.x[b], image)
                        r2 = r.dot(r)
                        if self.ps.state.kind[b] == FLUID and r2 < 4.0 * h * h:
                            wv = kernels.w(models.kernel, ti.sqrt(r2), h) * m / self.ps.state.rho[b]
                            vol += wv
                            pvol += wv * self.ps.p[b]
            sums[k, 0] = vol
            sums[k, 1] = pvol

    @ti.kernel
    def _highest(self, x_probe: float, window: float, rho_top: float) -> int:
        """Highest near-surface fluid particle within `window` of x_probe (world frame) into z_top."""
        self.z_top[None] = -1e30
        found = 0
        for i in range(self.ps.n):
            x = self.ps.state.x[i]
            if (self.ps.state.kind[i] == FLUID and ti.abs(x[0] - x_probe) < window
                    and self.ps.state.rho[i] < rho_top):
                ti.atomic_max(self.z_top[None], x[1])
                found += 1
        return found

    def highest_particle(self, x_probe_world: float) -> float:
        rho0, g, c0 = self.prm.get("rho0"), self.prm.get("g"), self.prm.get("c0")
        rho_top = rho0 * (1.0 + g * 2.0 * self.dp / (c0 * c0))
        window = self.dp
        while window <= 8.0 * self.dp:
            if self._highest(x_probe_world, window, rho_top) > 0:
                return float(self.z_top[None]) + 0.5 * self.dp
            window *= 2.0
        return float("nan")

    def measure(self, models, shift: float) -> list[float]:
        """Probe values, in declaration order; the grid must be freshly sorted."""
        if not self.probes:
            return []
        self._sample(models, shift, self.sums)
        vol, pvol = self.sums[:, 0], self.sums[:, 1]
        values = []
        for p, sl in zip(self.probes, self.slices):
            if p.type == "elevation" and p.method == "max_particle":
                values.append(self.highest_particle(p.x + shift) - self.still_level)
            elif p.type == "elevation":
                values.append(surface_height(vol[sl], self.dz) - self.still_level)
            else:
                values.append(float(pvol[sl][0] / vol[sl][0]) if vol[sl][0] >= DRY_FRACTION else 0.0)
        return values


def surface_height(phi: np.ndarray, dz: float) -> float:
    """Highest z (samples at k dz) where phi falls through SURFACE_FRACTION; 0 if dry."""
    wet = np.flatnonzero(phi >= SURFACE_FRACTION)
    if wet.size == 0:
        return 0.0
    k = int(wet[-1])
    if k == len(phi) - 1:
        return k * dz
    return (k + (phi[k] - SURFACE_FRACTION) / (phi[k] - phi[k + 1])) * dz
