"""DFSPH's neighbour passes (Bender & Koschier 2015, 2017; SPEC section 9).

After each sort, `neighbours` lists every particle's partners within 2h with their gradient
factors F (grad W_ab = F r_ab; a wall particle lists its fluid partners only: its wall
partners move with it), and sums the density and the diagonal of the pressure system

    rho_a   = sum_b m W_ab                       (fluid and wall partners, and a itself)
    alpha_a = rho_a / (|sum_b m grad W_ab|^2 + sum_{b fluid} |m grad W_ab|^2)

(a wall particle: the second term alone; 0 behind the layer that faces the fluid,
WALL_SHARE); on one thread it meets each pair once, from its lower index.  The other passes
visit only that list: the turbulence stress, the non-pressure accelerations, v* = v + dt a,
and the pressure p = rho^2 (q + q_v) of the last solves
(`solve.PressureSolve` holds the solves).  Walls and the baffle are boundary particles on the
fluid's lattice, at least 2h thick, each of the fluid particle's mass (the lattice mass,
`solver.lattice_mass`, which makes a full lattice sum to rho0); a wall's velocity is the
tank's, so a moving wall pushes the fluid through v_ab.
"""
import taichi as ti

from ..forces.params import C, pair_constants
from ..models import Viscosity, boundary, kernels, turbulence, viscosity
from ..particles import EXCLUDED
from ..scene import FLUID

# A wall particle is solved only where the fluid gives at least this share of rho0 to its
# summed density (the layer facing the fluid: ~0.2; the next one, 0.005-0.05): a particle
# deeper in the wall hardly moves the fluid, and its own density constraint, which the fluid
# cannot meet, would leave the system without a solution (a null space with a right-hand side).
WALL_SHARE = 0.1
MAX_NEIGHBOURS = 40  # partners within 2h: ~21 at rest (Wendland, h = 1.3 dp)
# Each listed pair's F is kept in 32 bits whatever the precision: the passes over the list are
# bound by memory (1.1-1.2x a step at dp 0.008 in f64, docs/dfsph.md), and F rounded to 6e-8
# is the same from both sides of a pair (the same |r|), so the system stays symmetric and
# positive semi-definite, far finer than the solves' tolerances (1e-3).  The factor alpha sums
# the rounded F too: it stays the exact diagonal of the system the passes apply.
FACTOR_TYPE = ti.f32


@ti.data_oriented
class PressurePasses:
    """The neighbour list of the last sort, the DFSPH factor, and the passes over them."""

    def __init__(self, ps, grid, prm, real, serial: bool):
        self.ps, self.grid, self.prm, self.real, self.serial = ps, grid, prm, real, serial
        n = ps.n
        self.max_neighbours = MAX_NEIGHBOURS
        self.partner = ti.field(ti.i32, (n, MAX_NEIGHBOURS))
        self.factor = ti.field(FACTOR_TYPE, (n, MAX_NEIGHBOURS))  # F_ab of each listed partner
        self.count = ti.field(ti.i32, n)
        self.alpha = ti.field(real, n)
        self.grad_sum = ti.Vector.field(2, real, n)  # sum_b m grad W_ab, while the list is built
        self.share = ti.field(real, n)  # the fluid partners' part of rho_a, while the list is built
        # on one thread, where each pair is met once: a's partners of a lower index (the list's head)
        self.lower = ti.field(ti.i32, n) if serial else None
        self.v_max = ti.field(real, ())
        self.acc_max = ti.field(real, ())
        self.tau = None  # T = tau / rho, allocated with a turbulence model

    def allocate_for(self, models) -> None:
        """Allocate what `models` needs beyond the base fields (once; never freed)."""
        if models.turbulent and self.tau is None:
            self.tau = turbulence.stress_field(self.real, self.ps.n)

    def fields(self):
        return [f for f in (self.partner, self.factor, self.count, self.alpha, self.grad_sum, self.share, self.lower,
                            self.tau) if f is not None]

    @ti.func
    def separation(self, xa, b):
        """x_a - x_b, of the nearest periodic image along a periodic x."""
        r = xa - self.ps.state.x[b]
        if ti.static(self.grid.periodic):
            r[0] -= self.grid.period_x * ti.round(r[0] / self.grid.period_x)
        return r

    @ti.kernel
    def neighbours(self, models: ti.template()) -> ti.i32:
        """`_neighbours` as a launch of its own."""
        return self._neighbours(models)

    @ti.func
    def _neighbours(self, models: ti.template()):
        """List the partners, sum rho and alpha; returns how many particles had more partners
        than the list holds.  On one thread each pair is met once, from its lower index, and
        written to both sides (F_ba = F_ab, grad W_ba = -grad W_ab): half the distances and
        kernels of a scan from both ends, and the lists come out in the order of the partners'
        index, as that scan finds them (the sums add in another order: round-off).  Threads
        and GPUs scan from both ends, each particle writing its own sums and list only (the
        scatter ran off on Vulkan: a shaken tank's density solve failed within 25 steps)."""
        ps, grid = self.ps, self.grid
        consts = pair_constants(self.prm, models)
        h, m, inv_h, a_h2, support2 = consts[C.H], consts[C.M], consts[C.INV_H], consts[C.A_H2], consts[C.SUPPORT2]
        rho0 = consts[C.RHO0]
        w0 = kernels.w(models.kernel, 0.0, h)
        tiny = 1e-6 * (m * a_h2 * h) ** 2  # (m |grad W| at q ~ 1)^2 ~ (m a_D / h^3)^2, times 1e-6: no partner
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            ps.drho[a] = 0.0
            self.count[a] = 0
            if ps.state.kind[a] != EXCLUDED and ps.cell[a] != grid.out:
                ps.state.rho[a] = m * w0
                self.grad_sum[a] = ti.Vector([0.0, 0.0])
                self.alpha[a] = 0.0  # sum_{b fluid} |m grad W_ab|^2 until the last loop
                self.share[a] = 0.0
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            ca, kind_a = ps.cell[a], ps.state.kind[a]
            if kind_a != EXCLUDED and ca != grid.out:  # walls too: they take part in the solves
                xa, fluid_a = ps.state.x[a], kind_a == FLUID
                if ti.static(self.serial):
                    self.lower[a] = self.count[a]  # the lower partners' scans came first
                ix, iz = ca % grid.ncx, ca // grid.ncx
                # a's own sums in registers, stored once, as in `krylov._pushes` (1.03x this pass)
                rho_a, grad_a, alpha_a, share_a = 0.0, ti.Vector([0.0, 0.0]), 0.0, 0.0
                listed = self.count[a]
                for dz, k in ti.static(ti.ndrange((-1, 2), grid.segments)):
                    b0, b1, shift = grid.row_segment(ix, iz + dz, k)
                    if ti.static(self.serial):
                        b0 = ti.max(b0, a + 1)  # the lower partners met this pair already
                    for b in range(b0, b1):
                        r = grid.separation(xa, ps.state.x[b], shift)
                        r2 = r.dot(r)
                        if r2 < support2 and b != a:
                            dist = ti.sqrt(r2)
                            f = ti.cast(kernels.grad_factor_q(models.kernel, dist * inv_h, a_h2), FACTOR_TYPE)
                            w = m * kernels.w(models.kernel, dist, h)
                            g = m * f * r
                            fluid_b = ps.state.kind[b] == FLUID
                            rho_a += w
                            grad_a += g
                            if fluid_b:
                                alpha_a += g.dot(g)
                                share_a += w
                            if fluid_a or fluid_b:  # a wall's wall partners move with it: unlisted
                                self._list(a, listed, b, f)
                                listed += 1
                            if ti.static(self.serial):  # b's side of the pair
                                ps.state.rho[b] += w
                                self.grad_sum[b] -= g
                                if fluid_a:
                                    self.alpha[b] += g.dot(g)
                                    self.share[b] += w
                                if fluid_a or fluid_b:
                                    self._list(b, ti.atomic_add(self.count[b], 1), a, f)
                ps.state.rho[a] += rho_a
                self.grad_sum[a] += grad_a
                self.alpha[a] += alpha_a
                self.share[a] += share_a
                self.count[a] = listed
        overflow = 0
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            kind_a = ps.state.kind[a]
            if kind_a != EXCLUDED and ps.cell[a] != grid.out:
                if self.count[a] > self.max_neighbours:
                    overflow += 1
                    self.count[a] = self.max_neighbours
                    if ti.static(self.serial):
                        self.lower[a] = ti.min(self.lower[a], self.max_neighbours)
                rho, grad_sum = ps.state.rho[a], self.grad_sum[a]
                denominator = self.alpha[a]  # a wall does not move: only its partners answer its pressure
                if kind_a == FLUID:
                    denominator += grad_sum.dot(grad_sum)
                elif self.share[a] < WALL_SHARE * rho0:
                    denominator = 0.0  # a wall particle behind the first layer: not solved (q = 0)
                self.alpha[a] = rho / denominator if denominator > tiny else 0.0
                ps.inv_rho[a] = 1.0 / rho
            else:
                ps.inv_rho[a] = 1.0 / rho0
                ps.p[a] = 0.0
                self.alpha[a] = 0.0
        return overflow

    @ti.func
    def _list(self, a, j, b, f):
        """b as a's partner j, of gradient factor f (one counted past the list's end is not kept)."""
        if j < self.max_neighbours:
            self.partner[a, j] = b
            self.factor[a, j] = f

    @ti.kernel
    def stress(self, models: ti.template()):
        """`_stress` as a launch of its own."""
        self._stress(models)

    @ti.func
    def _stress(self, models: ti.template()):
        """The turbulence model's T = tau / rho of each fluid particle, from its velocity gradient."""
        ps = self.ps
        consts = pair_constants(self.prm, models)
        m = consts[C.M]
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            tau = ti.Vector([0.0, 0.0, 0.0])
            if ps.state.kind[a] == FLUID:
                xa, va = ps.state.x[a], ps.state.v[a]
                grad = ti.Matrix.zero(self.real, 2, 2)
                for j in range(self.count[a]):
                    b = self.partner[a, j]
                    r = self.separation(xa, b)
                    grad += (m * ps.inv_rho[b] * self.factor[a, j]) * (ps.state.v[b] - va).outer_product(r)
                tau = turbulence.stress(models.turbulence, grad, self.prm.cs[None], self.prm.ci[None],
                                        self.prm.sps_delta[None], consts[C.H])
            self.tau[a] = tau

    @ti.kernel
    def non_pressure(self, models: ti.template()):
        """`_non_pressure` as a launch of its own."""
        self._non_pressure(models)

    @ti.func
    def _non_pressure(self, models: ti.template()):
        """Each fluid particle's acceleration from gravity, the viscosity model and the turbulence
        stress into `acc`; max |v| and max |acc| into `v_max`, `acc_max`."""
        ps = self.ps
        consts = pair_constants(self.prm, models)
        h, m, eta2, c0 = consts[C.H], consts[C.M], consts[C.ETA2], consts[C.C0]
        body = ti.Vector([self.prm.g_x[None], -self.prm.g[None]])
        self.v_max[None] = 0.0
        self.acc_max[None] = 0.0
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            if ps.state.kind[a] == FLUID:
                xa, va, rho_a = ps.state.x[a], ps.state.v[a], ps.state.rho[a]
                tau_a = ti.Vector([0.0, 0.0, 0.0])
                if ti.static(models.turbulent):
                    tau_a = self.tau[a] * ps.inv_rho[a]
                acc = body
                for j in range(self.count[a]):
                    b, f = self.partner[a, j], self.factor[a, j]
                    r = self.separation(xa, b)
                    r2 = r.dot(r)
                    dv = va - ps.state.v[b]
                    inv_r2 = 1.0 / (r2 + eta2)
                    inv_rho_sum = 1.0 / (rho_a + ps.state.rho[b])
                    wall_factor = boundary.wall_factor(ps.state.kind[b] == FLUID, consts[C.ALPHA_BOUND])
                    if ti.static(models.viscosity == Viscosity.ARTIFICIAL):
                        pi_ab = viscosity.artificial(consts[C.ALPHA], wall_factor, h, c0, dv.dot(r), inv_r2,
                                                     inv_rho_sum)
                        acc -= m * pi_ab * f * r
                    if ti.static(models.viscosity == Viscosity.LAMINAR):
                        acc += viscosity.laminar(m, consts[C.NU], wall_factor, r2, f, inv_r2, inv_rho_sum, dv)
                    if ti.static(models.turbulent):  # walls carry T = 0
                        acc += turbulence.momentum(m, f, tau_a, self.tau[b] * ps.inv_rho[b], r)
                ps.acc[a] = acc
                ti.atomic_max(self.v_max[None], va.norm())
                ti.atomic_max(self.acc_max[None], acc.norm())

    @ti.kernel
    def accelerate(self, dt: float):
        """`_accelerate` as a launch of its own."""
        self._accelerate(dt)

    @ti.func
    def _accelerate(self, dt):
        """Keep level n (for `back_to_level_n`), then v* = v + dt acc of the fluid."""
        ps = self.ps
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            ps.state.x_n[a], ps.state.v_n[a], ps.state.rho_n[a] = ps.state.x[a], ps.state.v[a], ps.state.rho[a]
            if ps.state.kind[a] == FLUID:
                ps.state.v[a] += dt * ps.acc[a]

    @ti.kernel
    def pressure(self, q: ti.template(), q_v: ti.template()):
        """`_pressure` as a launch of its own."""
        self._pressure(q, q_v)

    @ti.func
    def _pressure(self, q: ti.template(), q_v: ti.template()):
        """p = rho^2 (q + q_v): the pressure both solves of the last step applied, which the
        probes read.  The divergence solve takes back the part of the density solve's push
        that only moved particles to rho0, so the sum is the quieter (p_low's row-to-row
        change at dp 0.012 over 0-1.5 s: 207 Pa against 455 Pa for the density solve's alone)."""
        ps = self.ps
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            p = 0.0
            if ps.state.kind[a] != EXCLUDED:
                p = ps.state.rho[a] ** 2 * (q[a] + q_v[a])
            ps.p[a] = p

    @ti.kernel
    def max_compression(self) -> float:
        """max (rho - rho0) / rho0 over the fluid (a summed density falls below rho0 at the free
        surface by the missing neighbours, which is not an error)."""
        worst = 0.0
        rho0 = self.prm.rho0[None]
        for a in range(self.ps.n):
            if self.ps.state.kind[a] == FLUID:
                ti.atomic_max(worst, self.ps.state.rho[a] / rho0 - 1.0)
        return worst
