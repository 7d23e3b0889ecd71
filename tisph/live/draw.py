"""Particle positions and colours for the live window, computed on the device.

The window draws every frame, so nothing goes through NumPy but one scalar per
particle (for the colour range): a first kernel computes the quantity (speed |v|,
pressure, or the SPH vorticity omega_a = sum_b (m / rho_b) ((v_b - v_a) x grad W_ab) . e_y,
SPEC section 7, over the neighbours of the last sort); a second one maps it through
the colour table into the GGUI fields, with greys for walls and baffle and excluded
particles moved off the canvas.
"""
import numpy as np
import taichi as ti

from ..models import kernels
from ..render import colormaps
from ..scene import BAFFLE, FLUID, WALL

SPEED, PRESSURE, VORTICITY = 0, 1, 2
BY_NAME = {"velocity": SPEED, "pressure": PRESSURE, "vorticity": VORTICITY}
OFF_CANVAS = -10.0


@ti.data_oriented
class ParticleColours:
    def __init__(self, solver):
        self.solver = solver
        ps = solver.particles
        self.value = ti.field(ti.f32, ps.n)
        self.pos = ti.Vector.field(2, ti.f32, ps.n)
        self.col = ti.Vector.field(3, ti.f32, ps.n)
        n = len(colormaps.SEQUENTIAL)
        self.tables = {name: ti.Vector.field(3, ti.f32, n) for name in ("sequential", "diverging")}
        self.tables["sequential"].from_numpy(colormaps.SEQUENTIAL.astype(np.float32))
        self.tables["diverging"].from_numpy(colormaps.DIVERGING.astype(np.float32))

    def fluid_values(self, quantity: str) -> np.ndarray:
        """The quantity at every fluid particle (order of memory), for the colour range."""
        self._values(BY_NAME[quantity], self.solver.models.kernel)
        kind = self.solver.particles.state.kind.to_numpy()
        return self.value.to_numpy()[kind == FLUID]

    def fill(self, quantity: str, lo: float, hi: float, box, area, size) -> None:
        """Canvas positions (fractions, y up) inside `area` of a `size` window, and colours."""
        x0, z0, x1, z1 = box
        ax0, ay0, ax1, ay1 = area
        scale = min((ax1 - ax0) * size[0] / (x1 - x0), (ay1 - ay0) * size[1] / (z1 - z0))
        table = self.tables["diverging" if quantity == "vorticity" else "sequential"]
        self._fill(table, lo, hi, x0, z0, scale, ax0 * size[0], ay0 * size[1], size[0], size[1])
        return scale

    @ti.kernel
    def _values(self, quantity: ti.template(), kernel: ti.template()):
        ps, grid, prm = self.solver.particles, self.solver.grid, self.solver.prm
        for a in range(ps.n):
            value = 0.0
            if ps.state.kind[a] == FLUID:
                if ti.static(quantity == SPEED):
                    value = ps.state.v[a].norm()
                elif ti.static(quantity == PRESSURE):
                    value = ps.p[a]
                else:
                    value = self._vorticity(kernel, a, grid, ps, prm)
            self.value[a] = value

    @ti.func
    def _vorticity(self, kernel: ti.template(), a, grid, ps, prm):
        h, m = prm.h[None], prm.m[None]
        inv_h = 1.0 / h
        a_h2 = kernels.normalisation(kernel, h) * inv_h * inv_h
        xa, va = ps.state.x[a], ps.state.v[a]
        omega = 0.0
        ca = ps.cell[a]
        if ca != grid.out:
            ix, iz = ca % grid.ncx, ca // grid.ncx
            for dz, k in ti.static(ti.ndrange((-1, 2), grid.segments)):
                b0, b1, shift = grid.row_segment(ix, iz + dz, k)
                for b in range(b0, b1):
                    r = grid.separation(xa, ps.state.x[b], shift)
                    r2 = r.dot(r)
                    if r2 < 4.0 * h * h and ps.state.kind[b] == FLUID:
                        f = kernels.grad_factor_q(kernel, ti.sqrt(r2) * inv_h, a_h2)
                        dv = ps.state.v[b] - va
                        omega += m / ps.state.rho[b] * f * (dv[1] * r[0] - dv[0] * r[1])
        return omega

    @ti.kernel
    def _fill(self, table: ti.template(), lo: float, hi: float, x0: float, z0: float, scale: float,
              px0: float, py0: float, width: float, height: float):
        ps = self.solver.particles
        top = table.shape[0] - 1
        for a in range(ps.n):
            kind = ps.state.kind[a]
            x = ps.state.x[a]
            self.pos[a] = ti.Vector([(px0 + (x[0] - x0) * scale) / width, (py0 + (x[1] - z0) * scale) / height])
            c = ti.Vector([0.0, 0.0, 0.0])
            if kind == FLUID:
                s = ti.min(ti.max((self.value[a] - lo) / (hi - lo), 0.0), 1.0) * top
                i = ti.min(ti.cast(s, ti.i32), top - 1)
                f = s - i
                c = table[i] * (1.0 - f) + table[i + 1] * f
            elif kind == WALL:
                c = ti.Vector([0.72, 0.72, 0.72])
            elif kind == BAFFLE:
                c = ti.Vector([0.32, 0.32, 0.32])
            else:
                self.pos[a] = ti.Vector([OFF_CANVAS, OFF_CANVAS])
            self.col[a] = c
