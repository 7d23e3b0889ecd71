"""The gather traversal (GPUs): every particle sums over all its neighbours in the cells, one
thread each, and writes only its own sums; also the turbulence stress pass of every traversal."""
import taichi as ti

from ..models import kernels, turbulence
from ..particles import EXCLUDED
from ..scene import FLUID
from .params import C


class GatherPass:
    """`Interaction`'s gather traversal (a mixin: the fields are `Interaction`'s)."""

    @ti.func
    def _gather(self, models: ti.template()):
        """Every particle's acceleration and density rate, over the cells."""
        ps = self.ps
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            ca, kind_a = ps.cell[a], ps.state.kind[a]
            acc = ti.Vector([0.0, 0.0])
            drho = 0.0
            if ca != self.grid.out and kind_a == FLUID:
                acc, drho = self._fluid_sums(models, a, ca)
            elif ca != self.grid.out and kind_a != EXCLUDED:
                drho = self._boundary_sum(models, a, ca)
            ps.acc[a] = acc
            ps.drho[a] = drho

    @ti.func
    def _prepare_all(self, models: ti.template()):
        """`_prepare` for every particle, a parallel loop (a function's outermost loop is
        offloaded as the kernel's own: checked in Taichi's IR)."""
        ti.loop_config(serialize=self.serial)
        for i in range(self.ps.n):
            self._prepare(models, i)

    @ti.func
    def _prepare_and_stress(self, models: ti.template()):
        """Every particle's equation of state, then the turbulence stress T of the fluid ones,
        which needs every 1/rho first."""
        ps = self.ps
        self._prepare_all(models)
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            tau = ti.Vector([0.0, 0.0, 0.0])
            if ps.cell[a] != self.grid.out and ps.state.kind[a] == FLUID:
                tau = self._stress(models, a, ps.cell[a])
            self.tau[a] = tau

    @ti.func
    def _boundary_sum(self, models: ti.template(), a, ca):
        """DBC: a boundary particle's density rate, from its fluid neighbours only."""
        x, v, kind = ti.static(self.ps.state.x, self.ps.state.v, self.ps.state.kind)
        consts = self.pair_constants(models)
        m, inv_h, a_h2, support2 = consts[C.M], consts[C.INV_H], consts[C.A_H2], consts[C.SUPPORT2]
        xa, va = x[a], v[a]
        drho = 0.0
        ix, iz = ca % self.grid.ncx, ca // self.grid.ncx
        for dz, k in ti.static(ti.ndrange((-1, 2), self.grid.segments)):
            b0, b1, shift = self.grid.row_segment(ix, iz + dz, k)
            for b in range(b0, b1):
                r = self.grid.separation(xa, x[b], shift)
                r2 = r.dot(r)
                if r2 < support2 and kind[b] == FLUID:
                    f = kernels.grad_factor_q(models.kernel, ti.sqrt(r2) * inv_h, a_h2)
                    drho += m * (va - v[b]).dot(r) * f
        return drho

    @ti.func
    def _stress(self, models: ti.template(), a, ca):
        """The turbulence model's stress T_a from the velocity gradient over all neighbours."""
        x, v = ti.static(self.ps.state.x, self.ps.state.v)
        prm = self.prm
        consts = self.pair_constants(models)
        h, m, inv_h, a_h2, support2 = consts[C.H], consts[C.M], consts[C.INV_H], consts[C.A_H2], consts[C.SUPPORT2]
        xa, va = x[a], v[a]
        grad = ti.Matrix.zero(self.real, 2, 2)
        ix, iz = ca % self.grid.ncx, ca // self.grid.ncx
        for dz, k in ti.static(ti.ndrange((-1, 2), self.grid.segments)):
            b0, b1, shift = self.grid.row_segment(ix, iz + dz, k)
            for b in range(b0, b1):
                r = self.grid.separation(xa, x[b], shift)
                r2 = r.dot(r)
                if r2 < support2:
                    f = kernels.grad_factor_q(models.kernel, ti.sqrt(r2) * inv_h, a_h2)
                    grad += turbulence.gradient_term(m * self.ps.inv_rho[b] * f, v[b] - va, r)
        return turbulence.stress(models.turbulence, grad, prm.cs[None], prm.ci[None], prm.sps_delta[None], h)

    @ti.func
    def _fluid_sums(self, models: ti.template(), a, ca):
        """A fluid particle's acceleration and density rate over all its neighbours.

        The self-pair (r = 0) is skipped: it adds nothing, but F(0) / (0 + eta^2) terms need not be formed.
        """
        ps = self.ps
        consts = self.pair_constants(models)
        support2 = consts[C.SUPPORT2]
        xa, va, pa = ps.state.x[a], ps.state.v[a], self._stored(a)
        tau_a = ti.Vector([0.0, 0.0, 0.0])
        if ti.static(models.turbulent):
            tau_a = self.tau[a] * pa[3]
        acc = ti.Vector([0.0, 0.0])
        drho, visc_dt = 0.0, 0.0
        ix, iz = ca % self.grid.ncx, ca // self.grid.ncx
        for dz, k in ti.static(ti.ndrange((-1, 2), self.grid.segments)):
            b0, b1, shift = self.grid.row_segment(ix, iz + dz, k)
            for b in range(b0, b1):
                r = self.grid.separation(xa, ps.state.x[b], shift)
                r2 = r.dot(r)
                if r2 < support2 and b != a:
                    pb = self._stored(b)
                    mom, cont, flux_a, _, abs_mu = self._pair(models, consts, b, r, r2, True, ps.state.kind[b] == FLUID,
                                                              va, ps.state.v[b], pa, pb,
                                                              self._reciprocals(consts, r2, pa, pb), tau_a)
                    acc += mom
                    drho += cont - flux_a * pb[3]
                    visc_dt = ti.max(visc_dt, abs_mu)
        return self._finish(acc, visc_dt, pa[2], va), drho

