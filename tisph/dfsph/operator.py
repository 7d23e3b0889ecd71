"""DFSPH's pressure operator over the neighbour list (Bender & Koschier 2015, 2017).

A pressure field q (q_a = p_a / rho_a^2) pushes the fluid by

    v_a -= dt u_a,   u_a = sum_b m (q_a + q_b) grad W_ab         (fluid a; walls do not move)

(the symmetric SPH pressure gradient), which changes D rho_a / Dt by -dt (A q)_a with

    (A q)_a = sum_b m (u_a - u_b) . grad W_ab                    (u_b = 0 for a wall b).

A is symmetric and positive semi-definite (sum_a p_a (A q)_a = sum_fluid u_a(p) . u_a(q), by
grad W_ab = -grad W_ba), and its diagonal is the denominator of the DFSPH factor,
|sum_b m grad W_ab|^2 + sum_{b fluid} |m grad W_ab|^2 = rho_a / alpha_a.  A wall's row is
regularised by WALL_REGULARISATION of its diagonal.  `solve.PressureSolve` solves with it.
"""
import taichi as ti

from ..scene import FLUID

# A wall particle's row of A gets this fraction of its diagonal added: where several wall
# particles meet the same few fluid particles (a splash at a wall, a corner) their pressures
# are not all determined by the fluid, and the regularisation picks the smallest.
WALL_REGULARISATION = 0.1


@ti.data_oriented
class PressureOperator:
    """u(q) and A q of one particle, and their terms of one listed pair; `ps`, `lists` (the
    neighbour list), `prm` and `real` are the subclass's."""

    @ti.func
    def _push_term(self, a, j, b, xa, s):
        """m F_ab s r_ab = s m grad W_ab: partner j (= b) of a's share of u_a, for s = q_a + q_b."""
        return (self.prm.m[None] * self.lists.factor[a, j] * s) * self.lists.separation(xa, b)

    @ti.func
    def _rate_term(self, a, j, b, xa, w):
        """m F_ab w . r_ab = m w . grad W_ab: partner j (= b) of a's share of sum_b m (f_a - f_b) .
        grad W_ab, for w = f_a - f_b."""
        return self.prm.m[None] * self.lists.factor[a, j] * w.dot(self.lists.separation(xa, b))

    @ti.func
    def _u(self, a, q: ti.template()):
        """u_a = sum_b m (q_a + q_b) grad W_ab over the listed partners (inactive ones hold q = 0)."""
        xa, qa = self.ps.state.x[a], q[a]
        u = ti.Vector([0.0, 0.0])
        for j in range(self.lists.count[a]):
            b = self.lists.partner[a, j]
            u += self._push_term(a, j, b, xa, qa + q[b])
        return u

    @ti.func
    def _rate(self, a, f: ti.template()):
        """sum_b m (f_a - f_b) . grad W_ab over the listed partners: D rho_a / Dt for f = v (a
        wall at the tank's velocity), or (A q)_a for f = u (0 at walls)."""
        xa, fa = self.ps.state.x[a], f[a]
        total = 0.0
        for j in range(self.lists.count[a]):
            b = self.lists.partner[a, j]
            total += self._rate_term(a, j, b, xa, fa - f[b])
        return total

    @ti.func
    def _rate_and_u(self, a, f: ti.template(), q: ti.template()):
        """`_rate(a, f)` and `_u(a, q)` in one loop over the partners."""
        xa, fa, qa = self.ps.state.x[a], f[a], q[a]
        total, u = 0.0, ti.Vector([0.0, 0.0])
        for j in range(self.lists.count[a]):
            b = self.lists.partner[a, j]
            total += self._rate_term(a, j, b, xa, fa - f[b])
            u += self._push_term(a, j, b, xa, qa + q[b])
        return total, u

    @ti.func
    def _diagonal(self, a):
        """A_aa = rho_a / alpha_a (see the module)."""
        return self.ps.state.rho[a] / self.lists.alpha[a]

    @ti.func
    def _inverse_diagonal(self, a):
        """The Jacobi preconditioner: 1 / A_aa, with a wall's regularisation on A_aa."""
        d = self._diagonal(a)
        if self.ps.state.kind[a] != FLUID:
            d *= 1.0 + WALL_REGULARISATION
        return 1.0 / d

    @ti.func
    def _apply(self, a, u: ti.template(), x: ti.template()):
        """(A x)_a of an active particle from u = u(x), with a wall's regularisation."""
        return self._regularised(a, self._rate(a, u), x)

    @ti.func
    def _regularised(self, a, ax, x: ti.template()):
        """(A x)_a from its unregularised part: a wall's row gets WALL_REGULARISATION A_aa x_a."""
        if self.ps.state.kind[a] != FLUID:
            ax += WALL_REGULARISATION * self._diagonal(a) * x[a]
        return ax
