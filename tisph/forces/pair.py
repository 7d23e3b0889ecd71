"""The terms of one pair of particles, and what a fluid particle's sums become.

For a pair a, b inside the support (r = x_a - x_b, grad W_ab = F r), `PairTerms._pair` gives

- continuity (thesis eq. 2.4):  drho_a/dt += m v_ab . grad W_ab
- momentum (eq. 2.11):          dv_a/dt  += -m (P_a + P_b) / (rho_a rho_b) grad W_ab
- the viscosity model           (`models.viscosity`: artificial Pi_ab, or laminar)
- the turbulence stress         (`models.turbulence`, with T = tau / rho from a first pass)
- density diffusion             (`models.density_diffusion`, between fluid particles)

and dynamic boundary particles (`models.boundary`) get only the continuity sum over fluid
neighbours.  `_finished` adds the body force (gravity, a uniform x force for channel
flows) and gives the particle's share of the time-step reductions (Monaghan & Kos 1999):
max |dv/dt|, min h / (c_a + max_b |mu_ab|) and max |v|.  Each traversal (`gather`,
`symmetric`, `listed`) calls these; model choices arrive as compile-time `Models`.
"""
import taichi as ti

from ..models import Viscosity, boundary, density_diffusion, eos, kernels, turbulence, viscosity
from .params import C, pair_constants


@ti.func
def _larger(x, y):
    """max(x, y) as one x86 maxsd: ti.max also orders NaNs, which costs two more instructions
    a call in the pair loop (a NaN here has already failed the run)."""
    return ti.select(x > y, x, y)


class PairTerms:
    """The pair physics and the reductions, shared by every traversal of `Interaction`."""

    @ti.func
    def clear_reductions(self):
        self.acc_max[None] = 0.0
        self.dt_cv_min[None] = 1e30
        self.v_max[None] = 0.0

    @ti.func
    def _prepare(self, models: ti.template(), i):
        """P, c and 1/rho of particle i from its density, once per evaluation; the symmetric
        pass also clears the sums its pairs add to."""
        ps, prm = self.ps, self.prm
        rho = ps.state.rho[i]
        ps.p[i], ps.c[i] = eos.pressure_and_sound(models.eos, models.gamma_is_7, rho, prm.rho0[None],
                                                  prm.c0[None], prm.gamma[None])
        ps.inv_rho[i] = 1.0 / rho
        if ti.static(self.symmetric):
            ps.acc[i] = ti.Vector([0.0, 0.0])
            ps.drho[i] = 0.0
            self.visc_dt[i] = 0.0

    @ti.func
    def _body_and_h(self):
        prm = self.prm
        return ti.Vector([prm.g_x[None], -prm.g[None]]), prm.h[None]

    @ti.func
    def _finished(self, acc, visc_dt, c_a, v_a, body, h):
        """A fluid particle's acceleration with the body forces, and its share of the reductions:
        (|dv/dt|, h / (c + max |mu|), |v|), which `_reduce` folds into the fields."""
        acc += body
        return acc, ti.Vector([acc.norm(), h / (c_a + visc_dt), v_a.norm()])

    @ti.func
    def _no_shares(self):
        """The shares of no particle: what `_fold` starts from."""
        return ti.Vector([0.0, 1e30, 0.0])

    @ti.func
    def _fold(self, shares, more):
        """Two sets of shares as one, folded as `_reduce`'s atomics fold them: a NaN in `more` is
        dropped (a blown-up run shows as an infinite |F| or is excluded)."""
        return ti.Vector([_larger(more[0], shares[0]), ti.select(more[1] < shares[1], more[1], shares[1]),
                          _larger(more[2], shares[2])])

    @ti.func
    def _reduce(self, shares):
        ti.atomic_max(self.acc_max[None], shares[0])
        ti.atomic_min(self.dt_cv_min[None], shares[1])
        ti.atomic_max(self.v_max[None], shares[2])

    @ti.func
    def _finish(self, acc, visc_dt, c_a, v_a):
        """`_finished` and `_reduce` for one particle (the gather pass)."""
        body, h = self._body_and_h()
        acc, shares = self._finished(acc, visc_dt, c_a, v_a, body, h)
        self._reduce(shares)
        return acc

    @ti.func
    def pair_constants(self, models: ti.template()):
        """`params.pair_constants` of this pass' numbers."""
        return pair_constants(self.prm, models)

    @ti.func
    def _stored(self, b):
        """(rho, P, c, 1/rho) of particle b as this evaluation's equation of state stored them."""
        ps = self.ps
        return ti.Vector([ps.state.rho[b], ps.p[b], ps.c[b], ps.inv_rho[b]])

    @ti.func
    def _state_of(self, models: ti.template(), consts, rho, inv_rho):
        """(rho, P, c, 1/rho) at density rho, computed (the listed pass: cheaper than loading)."""
        p, c = eos.pressure_and_sound_of_ratio(models.eos, models.gamma_is_7, rho * consts[C.INV_RHO0], consts[C.RHO0],
                                               consts[C.C0], consts[C.GAMMA])
        return ti.Vector([rho, p, c, inv_rho])

    @ti.func
    def _reciprocals(self, consts, r2, pa, pb):
        """(1 / (r^2 + eta^2), 1 / (rho_a + rho_b)) of a pair, by two divisions."""
        return ti.Vector([1.0 / (r2 + consts[C.ETA2]), 1.0 / (pa[0] + pb[0])])

    @ti.func
    def _pair(self, models: ti.template(), consts, b, r, r2, fluid_a, fluid_b, va, vb, pa, pb, recip, tau_a):
        """The terms of the pair (a, b), r = x_a - x_b inside the support, a or b fluid;
        `pa`, `pb`: (rho, P, c, 1/rho) of a and b; `recip`: `_reciprocals`.

        Returns the momentum term on a (b gets its opposite: every part is antisymmetric),
        the continuity term m v_ab . grad W_ab (the same for both), the diffusion fluxes
        c_a, c_b such that a gets -c_a / rho_b and b gets -c_b / rho_a, and |mu_ab|.
        `consts` holds the numbers of `pair_constants`.
        """
        prm = self.prm
        h, m, inv_h, a_h2 = consts[C.H], consts[C.M], consts[C.INV_H], consts[C.A_H2]
        rho_a, p_a, c_a, inv_rho_a = pa[0], pa[1], pa[2], pa[3]
        f = kernels.grad_factor_q(models.kernel, ti.sqrt(r2) * inv_h, a_h2)
        dv = va - vb
        dvr = dv.dot(r)
        inv_r2, inv_rho_sum = recip[0], recip[1]
        mu = h * dvr * inv_r2
        cont = m * dvr * f
        rho_b, inv_rho_b = pb[0], pb[3]
        cbar = 0.5 * (c_a + pb[2])
        both = fluid_a and fluid_b
        wall_factor = boundary.wall_factor(both, consts[C.ALPHA_BOUND])
        pi_ab = 0.0
        if ti.static(models.viscosity == Viscosity.ARTIFICIAL):
            pi_ab = viscosity.artificial(consts[C.ALPHA], wall_factor, h, cbar, dvr, inv_r2, inv_rho_sum)
        mom = -(m * (p_a + pb[1]) * inv_rho_a * inv_rho_b + m * pi_ab) * f * r
        if ti.static(models.viscosity == Viscosity.LAMINAR):
            mom += viscosity.laminar(m, consts[C.NU], wall_factor, r2, f, inv_r2, inv_rho_sum, dv)
        if ti.static(models.turbulent):  # walls carry T = 0
            mom += turbulence.momentum(m, f, tau_a, self.tau[b] * inv_rho_b, r)
        flux_a, flux_b = density_diffusion.fluxes(models.density_diffusion, models.eos, both, rho_a, rho_b, r[1],
                                                  consts[C.DELTA_H], cbar, m, r2, f, inv_r2, prm.rho0[None],
                                                  prm.g[None], prm.c0[None], prm.gamma[None])
        return mom, cont, flux_a, flux_b, ti.abs(mu)
