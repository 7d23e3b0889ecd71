"""DFSPH's two pressure solves over the neighbour list: the active set, the set-up, the release.

Bender & Koschier (2015, 2017) solve each constraint by a Jacobi-style iteration whose
diagonal is the DFSPH factor; here the same linear system is solved by a Krylov method with
that diagonal as the preconditioner (`krylov.py`), which carries a pressure down a column of N
layers in O(N) iterations, not O(N^2): the density solve by conjugate gradients, the
divergence solve by conjugate residuals.  The solves stop on the residual, its mean and its
largest value.  Past the mean the divergence solve chases the largest residual of a few
particles, and there CR, which minimises the residual, takes 1.4-1.7x fewer iterations than CG,
which minimises A's energy norm of the error (docs/dfsph.md).  CR leaves more of the smooth
modes, which the residual hardly sees, in the stiffness carried from step to step, so the
divergence solve starts from DIVERGENCE_WARM_START of the last one.  The density solve's
smooth modes are the pressure at depth: CG keeps them.

The unknown is q_a = p_a / rho_a^2 of each active particle (fluid and wall); u(q), the push,
and A q, the change of D rho / Dt it makes, are `operator.py`'s.  The solves ask

    density:     rho_a + dt D rho_a/Dt (v*) - dt^2 (A q)_a = rho0    b_a = (rho*_a - rho0) / dt^2
    divergence:  D rho_a / Dt (v) - dt (A q)_a = 0                    b_a = (D rho_a / Dt) / dt

on the active set: particles with a listed partner and a summed density of at least
SURFACE_DENSITY rho0, or predicted to be compressed (the density solve).  The rest, the
free surface, keep q = 0 (Dirichlet p = 0).  Walls and the baffle are boundary particles with
a q of their own, solved with the fluid (Band et al. 2018's pressure boundaries), in the
layer that faces the fluid (`passes.WALL_SHARE`), their rows regularised (`operator.py`);
their velocity is the tank's, so a moving wall pushes the fluid through D rho / Dt.  A solve starts
from the last step's q (the warm start) and stops when the mean error left, over the active
fluid, is within its tolerance (density: |rho - rho0| / rho0; divergence: |D rho/Dt| / rho0
in 1/s) and the largest within `worst`.  The density solve then takes the particles whose q
came out negative (tension at the free surface) off the set and solves again (an active-set
pass, `release`): setting q to 0 after a solve instead leaves a push that no longer balances,
which set off the bottom corners of the 0.6 m deep tank at dp 0.01 within 30 steps.  The
velocity takes the push of the solved q.

u is linear in q, so a particle taken off the set (q_a to 0: at the set-up, where the last
step's q meets the new set, and at a release) changes u over its partners and the residual
over two rings of them only; `_drop` updates both there, where a pass over every list would
recompute them (docs/dfsph.md: 1.05-1.07x a step at dp 0.02, 1.045x at 0.008).
"""
import taichi as ti

from ..particles import EXCLUDED
from ..scene import FLUID
from .krylov import KrylovPasses

SURFACE_DENSITY = 0.99  # below this fraction of rho0 (and not compressed) a particle is free surface
# Still water at h = 1.5 dp read 1.009-1.011 rho g depth from the whole last stiffness (its
# divergence part drifting to -1.5 %), 1.003-1.007 from 0.95 of it (CG: 1.006-1.007)
DIVERGENCE_WARM_START = 0.95


@ti.data_oriented
class PressureSolve(KrylovPasses):
    """The Krylov work fields and the passes of one solve; `lists` holds the
    partners, their gradient factors, the DFSPH factor and the solve's scalars."""

    def __init__(self, ps, lists, prm, real, serial: bool):
        self.ps, self.lists, self.prm, self.real, self.serial = ps, lists, prm, real, serial
        n = ps.n
        self.rhs = ti.field(real, n)  # b
        self.r = ti.field(real, n)  # residual b - A q
        self.z = ti.field(real, n)  # preconditioned residual M^-1 r
        self.d = ti.field(real, n)  # search direction
        self.ad = ti.field(real, n)  # A d
        self.active = ti.field(ti.i32, n)
        self.u = ti.Vector.field(2, real, n)  # u(q) of the current q
        self.ud = ti.Vector.field(2, real, n)  # u(d)
        self.uz = ti.Vector.field(2, real, n)  # u(z)
        # On one thread an iteration meets each listed pair once and writes both sides (u_b's
        # term is -u_a's, A's the same in both rows): 1.02-1.14x a step at dp 0.008, 1.12x at
        # 0.012, 1.0x at 0.02 (docs/dfsph.md).  Threads and GPUs gather each row instead.
        self.scatter = serial
        # A row's sum: `_rates`' D rho / Dt, A q or A z unregularised (one thread), then an
        # iteration's A z, regularised (`_iterate`, either path)
        self.az = ti.field(real, n)
        self.last = ti.field(real, ())  # the last iteration's r . z (CG) or z . A z (CR); 0: d = z
        self.error = ti.field(real, ())  # mean error of the active fluid over rho0
        self.worst = ti.field(real, ())  # largest error over rho0
        self.n_active = ti.field(ti.i32, ())  # active fluid particles

    def fields(self):
        return [self.rhs, self.r, self.z, self.d, self.ad, self.az, self.active, self.u, self.ud, self.uz]

    # -- one solve --------------------------------------------------------------
    @ti.func
    def _select(self, dt, q: ti.template(), divergence: ti.template(), scale):
        """The active set, the right-hand side b and u = u(q) of the last step's q, in one pass
        over the lists; then q = 0 off the set (the rest is the warm start), u following by
        `_drop`, and the residual r = b - A q (`_rescore`).  Returns the mean error."""
        ps, lists = self.ps, self.lists
        if ti.static(divergence):
            ti.loop_config(serialize=self.serial)
            for a in range(ps.n):
                q[a] *= DIVERGENCE_WARM_START
        self.n_active[None] = 0
        if ti.static(self.scatter):  # `_rates(v)` and `_pushes(q, u)` in one loop: 1.23x apart
            ti.loop_config(serialize=True)
            for a in range(ps.n):
                self.az[a], self.u[a] = 0.0, ti.Vector([0.0, 0.0])
            ti.loop_config(serialize=True)
            for a in range(ps.n):
                xa, va, qa = ps.state.x[a], ps.state.v[a], q[a]
                rate, u = 0.0, ti.Vector([0.0, 0.0])  # a's terms in registers (`_pushes`)
                for j in range(lists.lower[a], lists.count[a]):
                    b = lists.partner[a, j]
                    c = self._rate_term(a, j, b, xa, va - ps.state.v[b])  # the same in row b
                    t = self._push_term(a, j, b, xa, qa + q[b])  # u_b's term is -t
                    rate += c
                    self.az[b] += c
                    u += t
                    if ps.state.kind[b] == FLUID:
                        self.u[b] -= t
                if ps.state.kind[a] == FLUID:
                    self.u[a] += u
                self.az[a] += rate  # through the field: `rate + az[a]` as the argument came out
                self._enter(a, dt, self.az[a], divergence)  # rounded otherwise in `launch`'s copy
        else:
            ti.loop_config(serialize=self.serial)
            for a in range(ps.n):
                rate, u = 0.0, ti.Vector([0.0, 0.0])
                if ps.state.kind[a] == FLUID:
                    rate, u = self._rate_and_u(a, ps.state.v, q)
                elif ps.state.kind[a] != EXCLUDED and lists.alpha[a] > 0.0:
                    rate = self._rate(a, ps.state.v)
                self.u[a] = u
                self._enter(a, dt, rate, divergence)
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            if not self.active[a] and q[a] != 0.0:
                self._drop(a, q, False)
        return self._rescore(q, scale, True)

    @ti.func
    def _enter(self, a, dt, rate, divergence: ti.template()):
        """Particle a's right-hand side b from its D rho / Dt `rate`, and whether it is on the set:
        solved (alpha > 0), and at least SURFACE_DENSITY rho0 or, in the density solve, to be
        compressed."""
        ps, rho0 = self.ps, self.prm.rho0[None]
        on, b = 0, 0.0
        if ps.state.kind[a] != EXCLUDED and self.lists.alpha[a] > 0.0:
            if ti.static(divergence):
                b = rate / dt
            else:
                b = (ps.state.rho[a] + dt * rate - rho0) / (dt * dt)
            if ps.state.rho[a] >= SURFACE_DENSITY * rho0 or (not divergence and b > 0.0):
                on = 1
        self.active[a] = on
        self.rhs[a] = b
        if on and ps.state.kind[a] == FLUID:
            self.n_active[None] += 1

    @ti.func
    def _drop(self, a, q: ti.template(), residual: ti.template()):
        """q_a = 0 (a leaves the set): u_a and u of a's fluid partners follow (u is linear in q:
        du_a = dq sum_b m grad W_ab, du_b = -dq m grad W_ab), and with `residual` so does r of
        the active rows they reach (`_follow`): two rings of partners, not a pass over every list."""
        ps, lists = self.ps, self.lists
        dq = -q[a]
        q[a] = 0.0
        xa = ps.state.x[a]
        own = ti.Vector([0.0, 0.0])
        for j in range(lists.count[a]):
            b = lists.partner[a, j]
            g = self._push_term(a, j, b, xa, dq)
            own += g
            if ps.state.kind[b] == FLUID:
                self._follow(b, -g, residual)
        if ps.state.kind[a] == FLUID:
            self._follow(a, own, residual)

    @ti.func
    def _follow(self, e, du, residual: ti.template()):
        """u_e += du, and with `residual` r -= the change of A q this makes on the active rows
        that see u_e (row e and its partners d: sum_d m F_ed du . r_ed, and m F_ed du . r_ed)."""
        ps, lists = self.ps, self.lists
        self.u[e] += du
        if ti.static(residual):
            xe = ps.state.x[e]
            total = 0.0
            for j in range(lists.count[e]):
                d = lists.partner[e, j]
                change = self._rate_term(e, j, d, xe, du)
                total += change
                if self.active[d]:
                    self.r[d] -= change
            if self.active[e]:
                self.r[e] -= total

    @ti.func
    def _rescore(self, q: ti.template(), scale, fresh: ti.template()):
        """z = M^-1 r and the errors of the active set, r = 0 off it, with r = b - A q computed from
        u (`fresh`) or as `_drop` left it; the next iteration starts along d = z (a restart).
        Returns the mean error (`_error`)."""
        ps = self.ps
        if ti.static(fresh and self.scatter):
            self._rates(self.u)
        total = 0.0
        self.worst[None] = 0.0
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            r, z = 0.0, 0.0
            if self.active[a]:
                r = self.r[a]
                if ti.static(fresh and self.scatter):
                    r = self.rhs[a] - self._regularised(a, self.az[a], q)
                elif ti.static(fresh):
                    r = self.rhs[a] - self._apply(a, self.u, q)
                z = r * self._inverse_diagonal(a)
                total += self._error(a, r, scale)
            self.r[a], self.z[a] = r, z
        self.last[None] = 0.0
        return self._mean(total)

    @ti.func
    def _release(self, q: ti.template()):
        """Take the particles whose q came out negative (tension) off the set, at q = 0, u and r
        following (`_drop`); returns how many (a solve then goes on from `_rescore`)."""
        ps = self.ps
        released = 0
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            if self.active[a] and q[a] < 0.0:
                self.active[a] = 0
                self._drop(a, q, True)
                released += 1
                if ps.state.kind[a] == FLUID:
                    self.n_active[None] -= 1
        return released

    @ti.kernel
    def begin(self, dt: float, q: ti.template(), divergence: ti.template(), scale: float) -> float:
        """Set up a solve from the last step's `q`; returns the mean error (`_select`)."""
        return self._select(dt, q, divergence, scale)

    @ti.kernel
    def iterate(self, q: ti.template(), scale: float, residuals: ti.template()) -> float:
        """One iteration as a launch of its own; returns the mean error."""
        return self._iterate(q, scale, residuals)

    @ti.kernel
    def release(self, q: ti.template()) -> ti.i32:
        """`_release` as a launch of its own."""
        return self._release(q)

    @ti.kernel
    def rescore(self, q: ti.template(), scale: float) -> float:
        """`_rescore` of the residual `_release` left, as a launch of its own; the mean error."""
        return self._rescore(q, scale, False)

    @ti.kernel
    def solve(self, dt: float, q: ti.template(), divergence: ti.template(), scale: float, tolerance: float,
              worst: float, cap: ti.i32, passes: ti.i32) -> ti.i32:
        """`_solve` as a launch of its own."""
        return self._solve(dt, q, divergence, scale, tolerance, worst, cap, passes)

    @ti.func
    def _solve(self, dt, q: ti.template(), divergence: ti.template(), scale, tolerance, worst, cap, passes):
        """A whole solve (on one thread: the loops inside a while run serially): iterate until
        the mean error is within `tolerance` and the largest within `worst`, then release the
        particles in tension and go on, `passes` times at most; `cap` iterations in all at
        most.  Returns the iterations."""
        error = self._select(dt, q, divergence, scale)
        done, left = 0, passes
        while left > 0:
            while (error > tolerance or self.worst[None] > worst) and done < cap:
                error = self._iterate(q, scale, divergence)
                done += 1
            left -= 1
            if left > 0:
                if self._release(q) > 0:
                    error = self._rescore(q, scale, False)
                else:
                    left = 0
        return done

    @ti.kernel
    def finish(self, dt: float):
        """`_finish` as a launch of its own."""
        self._finish(dt)

    @ti.func
    def _finish(self, dt):
        """The fluid takes the push of the solved q: v -= dt u(q) (`u` holds it)."""
        ps = self.ps
        ti.loop_config(serialize=self.serial)
        for a in range(ps.n):
            if ps.state.kind[a] == FLUID:
                ps.state.v[a] -= dt * self.u[a]
