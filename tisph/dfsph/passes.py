"""DFSPH's neighbour passes (Bender & Koschier 2015, 2017; SPEC section 9).

After each sort, `neighbours` lists every fluid particle's partners within 2h with their
gradient factors F (grad W_ab = F r_ab), sums the density and the DFSPH factor

    rho_a   = sum_b m W_ab                       (fluid and wall partners, and a itself)
    alpha_a = rho_a / (|sum_b m grad W_ab|^2 + sum_{b fluid} |m grad W_ab|^2),

and the pressure p_a = rho_a kappa_a of the last density solve.  The other passes visit
only that list.  Two solves make the velocity field incompressible:

    density solve:    rho*_a = rho_a + dt sum_b m v_ab . grad W_ab,
                      k_a = max(rho*_a - rho0, 0) alpha_a / dt^2
    divergence solve: k^v_a = max(D rho_a / Dt, 0) alpha_a          (0 where rho_a < rho0)

and each iteration pushes the velocities, v_a -= s sum_b m (k_a / rho_a + k_b / rho_b) grad W_ab
(s = dt, or 1 for the divergence stiffness, which holds dt already).  k >= 0: no tension at
the free surface.  A solve starts from the stiffness the last step's iterations added,
not from all it applied (as SPlisHSPlasH's DFSPH): with one-sided updates a stiffness
carried whole could only grow, step after step (it lifted the free surface off).  The
pressure is p_a = rho_a kappa_p with kappa_p all the density solve applied; kappa is a
pressure over density, so it does not scale with dt.
Walls and the baffle are boundary particles on the fluid's lattice, at least 2h thick, so
each has the fluid particle's mass: Akinci et al. (2012)'s volume 1 / sum_l W_kl over wall
neighbours alone is made for one-layer walls, and on these gives 1.26 dx dz at a wall face
and a fluid particle beside it 6.5 % over rest density (Wendland, h = 1.3 dp).  A wall
particle mirrors the pressure of each fluid particle it meets, plus the hydrostatic
difference between them (Adami et al. 2012's wall pressure, taken pair by pair):
p_w = max(p_a + rho (g - a_tank) . (x_w - x_a), 0).  The mirrored part enters the solves
(k_w = k_a); the difference is known before them (p_a as the last step solved it), and is
a non-pressure acceleration.  With the
mirror alone (Akinci's form) a fluid particle beside a side wall felt the vertical pressure
gradient of its fluid half only, sank, and set off a flow along the walls.  A wall's
velocity is the tank's, so a moving wall pushes the fluid through v_ab.
"""
import taichi as ti

from ..forces.params import C, pair_constants
from ..models import Viscosity, boundary, kernels, turbulence, viscosity
from ..particles import EXCLUDED
from ..scene import FLUID

MAX_NEIGHBOURS = 40  # partners within 2h: ~21 at rest (Wendland, h = 1.3 dp)
RELAXATION = 0.5  # of the Jacobi updates (IISPH's omega, Ihmsen et al. 2014)
FLUID_WEIGHT = 0.7  # of a fluid particle's push (Bender & Koschier: 1; diverged at dp 0.008)
SURFACE_DENSITY = 0.99  # below this fraction of rho0 a particle is at the free surface (no divergence solve)


@ti.data_oriented
class PressurePasses:
    """The neighbour list of the last sort, the DFSPH factor, and the passes over them."""

    def __init__(self, ps, grid, prm, real, serial: bool):
        self.ps, self.grid, self.prm, self.real, self.serial = ps, grid, prm, real, serial
        n = ps.n
        self.max_neighbours = MAX_NEIGHBOURS
        self.partner = ti.field(ti.i32, (n, MAX_NEIGHBOURS))
        self.factor = ti.field(real, (n, MAX_NEIGHBOURS))  # F_ab of each listed partner
        self.count = ti.field(ti.i32, n)
        self.alpha = ti.field(real, n)
        self.v_max = ti.field(real, ())
        self.acc_max = ti.field(real, ())
        self.worst = ti.field(real, ())  # the largest error of the last `residual`, over rho0
        self.error = ti.field(real, ())  # the mean error a `solve` ended with
        self.tau = None  # T = tau / rho, allocated with a turbulence model

    def allocate_for(self, models) -> None:
        """Allocate what `models` needs beyond the base fields (once; never freed)."""
        if models.turbulent and self.tau is None:
            self.tau = turbulence.stress_field(self.real, self.ps.n)

    def fields(self):
        return [f for f in (self.partner, self.factor, self.count, self.alpha, self.tau) if f is not None]

    @ti.func
    def _separation(self, xa, b):
        """x_a - x_b, of the nearest periodic image along a periodic x."""
        r = xa - self.ps.state.x[b]
        if ti.static(self.grid.periodic):
            r[0] -= self.grid.period_x * ti.round(r[0] / self.grid.period_x)
        return r

    @ti.kernel
    def neighbours(self, models: ti.template()) -> ti.i32:
        """List the partners, sum rho and alpha, and set p (fluid); returns how many fluid
        particles had more partners than the list holds."""
        ps, grid = self.ps, self.grid
        consts = pair_constants(self.prm, models)
        h, m, inv_h, a_h2, support2 = consts[C.H], consts[C.M], consts[C.INV_H], consts[C.A_H2], consts[C.SUPPORT2]
        rho0 = consts[C.RHO0]
        w0 = kernels.w(models.kernel, 0.0, h)
        tiny = 1e-6 * (m * a_h2 * h) ** 2  # (m |grad W| at q ~ 1)^2 ~ (m a_D / h^3)^2, times 1e-6: no partner
        overflow = 0
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            ca, n_a = ps.cell[a], 0
            ps.drho[a] = 0.0
            kind_a = ps.state.kind[a]
            if kind_a != EXCLUDED and ca != grid.out:  # walls too: they take part in the solves
                xa = ps.state.x[a]
                rho, grad_sum, sq = m * w0, ti.Vector([0.0, 0.0]), 0.0
                ix, iz = ca % grid.ncx, ca // grid.ncx
                for dz, k in ti.static(ti.ndrange((-1, 2), grid.segments)):
                    b0, b1, shift = grid.row_segment(ix, iz + dz, k)
                    for b in range(b0, b1):
                        r = grid.separation(xa, ps.state.x[b], shift)
                        r2 = r.dot(r)
                        if r2 < support2 and b != a:
                            dist = ti.sqrt(r2)
                            f = kernels.grad_factor_q(models.kernel, dist * inv_h, a_h2)
                            rho += m * kernels.w(models.kernel, dist, h)
                            g = m * f * r
                            grad_sum += g
                            fluid_b = ps.state.kind[b] == FLUID
                            if fluid_b:
                                sq += g.dot(g)
                            if fluid_b or kind_a == FLUID:  # a wall's wall partners move with it: unlisted
                                if n_a < self.max_neighbours:
                                    self.partner[a, n_a] = b
                                    self.factor[a, n_a] = f
                                n_a += 1
                if n_a > self.max_neighbours:
                    overflow += 1
                    n_a = self.max_neighbours
                denominator = sq  # a wall does not move: only its partners answer its stiffness
                if kind_a == FLUID:
                    denominator += grad_sum.dot(grad_sum)
                self.alpha[a] = rho / denominator if denominator > tiny else 0.0
                ps.state.rho[a] = rho
                ps.inv_rho[a] = 1.0 / rho
            else:
                ps.inv_rho[a] = 1.0 / rho0
                ps.p[a] = 0.0
            self.count[a] = n_a
        return overflow

    @ti.kernel
    def stress(self, models: ti.template()):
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
                    r = self._separation(xa, b)
                    grad += (m * ps.inv_rho[b] * self.factor[a, j]) * (ps.state.v[b] - va).outer_product(r)
                tau = turbulence.stress(models.turbulence, grad, self.prm.cs[None], self.prm.ci[None],
                                        self.prm.sps_delta[None], consts[C.H])
            self.tau[a] = tau

    @ti.kernel
    def non_pressure(self, models: ti.template(), tank_a: float):
        """Each fluid particle's acceleration from gravity, the viscosity model, the turbulence
        stress and the walls' hydrostatic pressure, into `acc`; max |v| and max |acc| into
        `v_max`, `acc_max`.  `tank_a`: the tank's acceleration d^2 S / dt^2 now."""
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
                    r = self._separation(xa, b)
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
    def begin(self, dt: float, warm: float, kappa: ti.template(), accelerate: ti.template()):
        """Set up a solve that starts from `warm` times the stiffness in `kappa` (the last
        step's), for a `push` to apply and add back.  `accelerate`: first keep level n and
        take v* = v + dt acc."""
        ps = self.ps
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            if ti.static(accelerate):
                ps.state.x_n[a], ps.state.v_n[a], ps.state.rho_n[a] = ps.state.x[a], ps.state.v[a], ps.state.rho[a]
            kind = ps.state.kind[a]
            if kind != EXCLUDED:
                if ti.static(accelerate):
                    if kind == FLUID:
                        ps.state.v[a] += dt * ps.acc[a]
                ps.drho[a] = warm * kappa[a]
                kappa[a] = 0.0

    @ti.kernel
    def residual(self, dt: float, kappa: ti.template(), divergence: ti.template(), n_active: ti.i32) -> float:
        """`_residual` as a launch of its own."""
        return self._residual(dt, kappa, divergence, n_active)

    @ti.func
    def _residual(self, dt, kappa: ti.template(), divergence: ti.template(), n_active):
        """Each fluid particle's change of stiffness into `drho` (see the module); returns the
        mean density error over rho0 that the changes answer, or with `divergence` the mean
        (D rho / Dt) / rho0 in 1/s."""
        ps = self.ps
        m, rho0 = self.prm.m[None], self.prm.rho0[None]
        total = 0.0
        self.worst[None] = 0.0
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            kind = ps.state.kind[a]
            if kind != EXCLUDED:
                xa, va, rho_a, alpha = ps.state.x[a], ps.state.v[a], ps.state.rho[a], self.alpha[a]
                rate = 0.0
                for j in range(self.count[a]):
                    b = self.partner[a, j]
                    rate += m * self.factor[a, j] * (va - ps.state.v[b]).dot(self._separation(xa, b))
                excess, per = rate, alpha  # stiffness per unit of D rho / Dt, or of rho
                if ti.static(not divergence):
                    excess, per = rho_a + dt * rate - rho0, alpha / (dt * dt)
                weight = FLUID_WEIGHT if excess > 0.0 and kind == FLUID else RELAXATION  # a release, and a wall, relaxed
                change = ti.max(kappa[a] + weight * excess * per, 0.0) - kappa[a]
                if ti.static(divergence):  # Bender & Koschier's one-sided update, none at the free surface
                    change = ti.max(excess, 0.0) * per * (1.0 if kind == FLUID else RELAXATION)
                    if rho_a < SURFACE_DENSITY * rho0:
                        change = 0.0
                ps.drho[a] = change
                if per > 0.0:
                    error = ti.abs(change) / ((1.0 if kind == FLUID else RELAXATION) * per) if ti.static(
                        divergence) else ti.abs(change) / (weight * per)
                    if kind == FLUID:
                        total += error
                    ti.atomic_max(self.worst[None], error / rho0)
        return total / (ti.max(n_active, 1) * rho0)

    @ti.kernel
    def push(self, scale: float, kappa: ti.template()):
        """`_push` as a launch of its own."""
        self._push(scale, kappa)

    @ti.kernel
    def solve(self, dt: float, scale: float, kappa: ti.template(), divergence: ti.template(), n_active: ti.i32,
              tolerance: float, worst: float, least: ti.i32, cap: ti.i32) -> ti.i32:
        """A whole solve in one launch (on one thread: the loops inside a while run serially):
        iterate `_push` and `_residual` until the mean error is within `tolerance` and the
        largest within `worst`, `least` iterations at least, `cap` at most; returns the
        iterations, and leaves the last mean error in `error`."""
        error = self._residual(dt, kappa, divergence, n_active)
        done = 0
        while (error > tolerance or self.worst[None] > worst or done < least) and done < cap:
            self._push(scale, kappa)
            error = self._residual(dt, kappa, divergence, n_active)
            done += 1
        self.error[None] = error
        return done

    @ti.func
    def _push(self, scale, kappa: ti.template()):
        """v_a -= scale sum_b m (k_a / rho_a + k_b / rho_b) grad W_ab with k = `drho` (a wall
        partner mirrors k_a), and add k to `kappa`."""
        ps = self.ps
        m = self.prm.m[None]
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            kind = ps.state.kind[a]
            if kind == FLUID:
                xa, k_a = ps.state.x[a], ps.drho[a] * ps.inv_rho[a]
                dv = ti.Vector([0.0, 0.0])
                for j in range(self.count[a]):
                    b = self.partner[a, j]
                    dv += (m * self.factor[a, j] * (k_a + ps.drho[b] * ps.inv_rho[b])) * self._separation(xa, b)
                ps.state.v[a] -= scale * dv
            if kind != EXCLUDED:  # a wall's stiffness acts on the fluid; the wall keeps the tank's motion
                kappa[a] += ps.drho[a]

    @ti.kernel
    def pressure(self, dt: float):
        """p = rho (kappa + kappa^v / dt): the pressure both solves of the last step applied
        (the divergence stiffness holds dt once more); the probes read it."""
        ps = self.ps
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            p = 0.0
            if ps.state.kind[a] != EXCLUDED:
                p = ps.state.rho[a] * (ps.state.kappa[a] + ps.state.kappa_v[a] / dt)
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
