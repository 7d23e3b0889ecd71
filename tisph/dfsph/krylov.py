"""DFSPH's Krylov iterations over the neighbour list: conjugate gradients and conjugate residuals.

Both solve A q = b (`operator.py`) on the active set with the DFSPH factor's diagonal as the
preconditioner M (M^-1 r = r / A_aa), each iteration one product with A (two passes over the
list: u(z), then A z), the new direction's A d and u(d) by linearity (A d = A z + beta A d_old).

    CG (Saad 2003, alg. 9.1):   s = r . z,    alpha = s / (d . A d)
    CR (Stiefel 1955; Saad 2003, alg. 6.20, in M's inner product):
                                 s = z . A z,  alpha = s / (A d . M^-1 A d)
    beta = s / the last s;  d = z + beta d;  q += alpha d;  r -= alpha A d;  z = M^-1 r

CG minimises A's energy norm of the error over the Krylov space, CR the residual
(`solve.py` says which solve takes which).  On one thread the operator passes meet each listed
pair once, from its lower index, and write both sides (`_pushes`, `_rates`); threads and GPUs
gather each row.
"""
import taichi as ti

from ..scene import FLUID
from .operator import PressureOperator


@ti.data_oriented
class KrylovPasses(PressureOperator):
    """The iteration's passes; the work fields (r, z, d, A d, u(z), u(d), ...) are `solve.PressureSolve`'s."""

    @ti.func
    def _pushes(self, f: ti.template(), out: ti.template()):
        """out_a = sum_b m (f_a + f_b) grad W_ab of every fluid particle (`_u` with f for q) on one
        thread, each listed pair met once, from its lower index: u_b's term is -u_a's.  a's own
        terms sum in a register (summed into out[a], each pair waited on the last one's store)."""
        ps, lists = self.ps, self.lists
        ti.loop_config(serialize=True)
        for a in range(ps.n):
            out[a] = ti.Vector([0.0, 0.0])
        ti.loop_config(serialize=True)
        for a in range(ps.n):
            xa, fa = ps.state.x[a], f[a]
            own = ti.Vector([0.0, 0.0])  # 1.33x this pass, 1.5x `_rates` (dp 0.008)
            for j in range(lists.lower[a], lists.count[a]):
                b = lists.partner[a, j]
                t = self._push_term(a, j, b, xa, fa + f[b])
                own += t
                if ps.state.kind[b] == FLUID:
                    out[b] -= t
            if ps.state.kind[a] == FLUID:
                out[a] += own

    @ti.func
    def _rates(self, f: ti.template()):
        """az_a = sum_b m (f_a - f_b) . grad W_ab (`_rate` of every particle) on one thread,
        each listed pair met once, from its lower index: the term is the same in row b."""
        ps, lists = self.ps, self.lists
        ti.loop_config(serialize=True)
        for a in range(ps.n):
            self.az[a] = 0.0
        ti.loop_config(serialize=True)
        for a in range(ps.n):
            xa, fa = ps.state.x[a], f[a]
            own = 0.0  # a's terms in a register (`_pushes`)
            for j in range(lists.lower[a], lists.count[a]):
                b = lists.partner[a, j]
                c = self._rate_term(a, j, b, xa, fa - f[b])
                own += c
                self.az[b] += c
            self.az[a] += own

    @ti.func
    def _error(self, a, r, scale):
        """|r| scale / rho0 of active particle a: its share of the mean error if it is fluid
        (returned), and into `worst` (walls too)."""
        e = ti.abs(r) * scale / self.prm.rho0[None]
        ti.atomic_max(self.worst[None], e)
        share = 0.0
        if self.ps.state.kind[a] == FLUID:
            share = e
        return share

    @ti.func
    def _mean(self, total):
        """The mean error of the active fluid from its summed `_error`s, into `error`."""
        self.error[None] = total / ti.max(self.n_active[None], 1)
        return self.error[None]

    @ti.func
    def _turn(self, a, beta, residuals: ti.template()):
        """The new direction at particle a, d = z + beta d, with u(d) = u(z) + beta u(d_old) and
        A d = A z + beta A d_old (u and A are linear); returns its share of the step's
        denominator, A d . M^-1 A d (`residuals`) or d . A d."""
        self.ud[a] = self.uz[a] + beta * self.ud[a]
        share = 0.0
        if self.active[a]:
            d = self.z[a] + beta * self.d[a]
            ad = self.az[a] + beta * self.ad[a]
            self.d[a], self.ad[a] = d, ad
            if ti.static(residuals):
                share = ad * ad * self._inverse_diagonal(a)
            else:
                share = d * ad
        return share

    @ti.func
    def _iterate(self, q: ti.template(), scale, residuals: ti.template()):
        """One iteration of conjugate residuals (`residuals`) or gradients: A z of the current z
        (u(z), then A: two passes), beta = s / the last s, d = z + beta d (`_turn`: A d and u(d)
        follow, no pass of their own), then q += alpha d, r -= alpha A d, z = M^-1 r, with
        s = z . A z, alpha = s / (A d . M^-1 A d) (CR), or s = r . z, alpha = s / (d . A d) (CG).
        Returns the mean error (`_error`)."""
        ps = self.ps
        if ti.static(self.scatter):  # each listed pair once, from its lower index (`lists.lower`)
            self._pushes(self.z, self.uz)
            self._rates(self.uz)
        else:
            ti.loop_config(serialize=self.serial)
            for a in range(ps.n):
                uz = ti.Vector([0.0, 0.0])
                if ps.state.kind[a] == FLUID:
                    uz = self._u(a, self.z)
                self.uz[a] = uz
        s = 0.0
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            if self.active[a]:
                az = 0.0
                if ti.static(self.scatter):
                    az = self._regularised(a, self.az[a], self.z)
                else:
                    az = self._apply(a, self.uz, self.z)
                self.az[a] = az  # regularised from here on (`_turn`)
                if ti.static(residuals):
                    s += self.z[a] * az
                else:
                    s += self.r[a] * self.z[a]
        beta = s / self.last[None] if self.last[None] > 0.0 else 0.0
        self.last[None] = s
        denominator = 0.0
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            denominator += self._turn(a, beta, residuals)
        step = s / denominator if denominator > 0.0 else 0.0
        total = 0.0
        self.worst[None] = 0.0
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            if self.active[a]:
                q[a] += step * self.d[a]
                r = self.r[a] - step * self.ad[a]
                self.r[a], self.z[a] = r, r * self._inverse_diagonal(a)
                total += self._error(a, r, scale)
            if ps.state.kind[a] == FLUID:
                self.u[a] += step * self.ud[a]
        return self._mean(total)
