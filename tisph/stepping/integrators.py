"""Time integration (SPEC section 5), in DualSPHysics' forms.

Symplectic position Verlet (Leimkuhler et al. 1996), two force evaluations a step:
    predictor:  r^{n+1/2} = r^n + dt/2 v^n,  v^{n+1/2} = v^n + dt/2 F^n,  rho^{n+1/2} = rho^n + dt/2 D^n
    corrector:  v^{n+1} = v^n + dt F^{n+1/2},  r^{n+1} = r^n + dt (v^{n+1} + v^n) / 2,
                rho^{n+1} = rho^n (2 - eps) / (2 + eps),  eps = -(D^{n+1/2} / rho^{n+1/2}) dt

Verlet (Verlet 1967; DualSPHysics), one force evaluation a step, with the level n - 1
kept in the x_n / v_n / rho_n slots:
    v^{n+1} = v^{n-1} + 2 dt F^n,  r^{n+1} = r^n + dt v^n + dt^2 F^n / 2,  rho^{n+1} = rho^{n-1} + 2 dt D^n,
and every `time.verlet_steps` steps (and the first) a plain Euler step
v^{n+1} = v^n + dt F^n, rho^{n+1} = rho^n + dt D^n, which keeps the two leapfrog
chains from drifting apart.

Boundary particles are moved by the prescribed tank motion (x = x_ref + S(t),
v = dS/dt) and integrate only their density, which never falls below rho0.
The corrector also takes out fluid particles that left the grid's box, whose
density left [rho_min, rho_max], or that are no longer finite
(DualSPHysics' PartsOut / RhopOut).
"""

import taichi as ti

from ..particles import EXCLUDED
from ..scene import FLUID


@ti.func
def is_finite(x) -> bool:
    """Neither NaN nor beyond 1e30 (a comparison with inf would not do: Taichi's fast math lets
    the compiler assume that no value is infinite)."""
    return x == x and ti.abs(x) < 1e30


@ti.data_oriented
class Integrator:
    """What both schemes share: boundary motion and the exclusion of failed fluid particles."""

    OUT_OF_BOX, DENSITY, NON_FINITE, THROUGH_WALL = 0, 1, 2, 3
    CAUSES = ("left the domain", "density outside [rho_min, rho_max]", "non-finite values",
              "passed through a wall")
    evaluations_per_step = 1

    def __init__(self, ps, grid, prm, tank: tuple[float, float, float, float, bool], serial: bool = False):
        """`tank`: inner length, height, dx, dz and whether it has a lid (tank frame)."""
        self.ps, self.grid, self.prm = ps, grid, prm
        self.length, self.height, self.dx, self.dz, self.lid = tank
        self.serial = serial
        self.excluded = ti.field(ti.i32, len(self.CAUSES))  # new exclusions of the last stage, by cause

    @ti.func
    def _in_wall(self, x, shift) -> bool:
        """Past the centre line of a wall's first particle layer, in the tank frame."""
        inside = x[1] < -0.5 * self.dz
        if ti.static(not self.grid.periodic):  # a periodic x has no side walls
            xt = x[0] - shift
            inside = inside or xt < -0.5 * self.dx or xt > self.length + 0.5 * self.dx
        if ti.static(self.lid):
            inside = inside or x[1] > self.height + 0.5 * self.dz
        return inside

    @ti.func
    def _finish_fluid(self, i, x, v, rho, shift) -> ti.i32:
        """Store a fluid particle's new state; exclude it if it failed. Returns 1 if excluded."""
        x = self.grid.wrap(x)
        self.ps.state.x[i], self.ps.state.v[i], self.ps.state.rho[i] = x, v, rho
        ix, iz = self.grid.cell_xz(x)
        cause = -1
        if not (is_finite(x[0]) and is_finite(x[1]) and is_finite(v[0]) and is_finite(v[1])
                and is_finite(rho)):
            cause = self.NON_FINITE
        elif not self.grid.inside(ix, iz):
            cause = self.OUT_OF_BOX
        elif self._in_wall(x, shift):
            cause = self.THROUGH_WALL
        elif rho < self.prm.rho_min[None] or rho > self.prm.rho_max[None]:
            cause = self.DENSITY
        excluded = 0
        if cause >= 0:
            self.ps.state.kind[i] = EXCLUDED
            self.ps.state.v[i] = ti.Vector([0.0, 0.0])
            ti.atomic_add(self.excluded[cause], 1)
            excluded = 1
        return excluded

    @ti.func
    def _move_boundary(self, i, shift, tank_v):
        self.ps.state.x[i] = self.ps.bound_ref[self.ps.state.pid[i]] + ti.Vector([shift, 0.0])
        self.ps.state.v[i] = ti.Vector([tank_v, 0.0])

    @ti.kernel
    def place_boundary(self, shift: float, tank_v: float):
        """Put the boundary particles where the motion says at the start of a run."""
        ti.loop_config(serialize=self.serial)
        for i in range(self.ps.n):
            kind = self.ps.state.kind[i]
            if kind != FLUID and kind != EXCLUDED:
                self._move_boundary(i, shift, tank_v)

    @ti.kernel
    def density_error(self) -> float:
        """max |rho / rho0 - 1| over the fluid: weak compressibility wants it near 1%."""
        worst = 0.0
        rho0 = self.prm.rho0[None]
        for i in range(self.ps.n):
            if self.ps.state.kind[i] == FLUID:
                ti.atomic_max(worst, ti.abs(self.ps.state.rho[i] / rho0 - 1.0))
        return worst

    @ti.func
    def clear_exclusions(self):
        for c in ti.static(range(len(self.CAUSES))):
            self.excluded[c] = 0

    def new_exclusions(self) -> list[int]:
        return [int(n) for n in self.excluded.to_numpy()]

    @ti.kernel
    def back_to_level_n(self):
        """`_back_to_level_n` as a launch of its own."""
        self._back_to_level_n()

    @ti.func
    def _back_to_level_n(self):
        """Undo the last step: every particle back to the level n kept in the *_n slots.

        Particles the step excluded stay marked, so the kept state shows which failed.
        """
        ti.loop_config(serialize=self.serial)
        for i in range(self.ps.n):
            self.ps.state.x[i] = self.ps.state.x_n[i]
            self.ps.state.v[i] = self.ps.state.v_n[i]
            self.ps.state.rho[i] = self.ps.state.rho_n[i]


@ti.data_oriented
class Symplectic(Integrator):
    evaluations_per_step = 2

    @ti.kernel
    def predictor(self, dt: float, shift: float, tank_v: float):
        rho0 = self.prm.rho0[None]
        ti.loop_config(serialize=self.serial)
        for i in range(self.ps.n):
            self.predict(i, 0.5 * dt, shift, tank_v, rho0)

    @ti.kernel
    def corrector(self, dt: float, shift: float, tank_v: float) -> ti.i32:
        """The corrector stage; returns how many fluid particles it excluded."""
        rho0 = self.prm.rho0[None]
        self.clear_exclusions()
        n_new = 0
        ti.loop_config(serialize=self.serial)
        for i in range(self.ps.n):
            n_new += self.correct(i, dt, shift, tank_v, rho0)
        return n_new

    @ti.func
    def predict(self, i, half, shift, tank_v, rho0):
        """Particle i's predictor stage (`half` = dt / 2), keeping level n in the *_n slots."""
        kind = self.ps.state.kind[i]
        if kind != EXCLUDED:
            x, v, rho = self.ps.state.x[i], self.ps.state.v[i], self.ps.state.rho[i]
            self.ps.state.x_n[i], self.ps.state.v_n[i], self.ps.state.rho_n[i] = x, v, rho
            if kind == FLUID:
                self.ps.state.x[i] = self.grid.wrap(x + half * v)
                self.ps.state.v[i] = v + half * self.ps.acc[i]
                self.ps.state.rho[i] = rho + half * self.ps.drho[i]
            else:
                self._move_boundary(i, shift, tank_v)
                self.ps.state.rho[i] = ti.max(rho + half * self.ps.drho[i], rho0)

    @ti.func
    def correct(self, i, dt, shift, tank_v, rho0) -> ti.i32:
        """Particle i's corrector stage; 1 if it excluded the particle."""
        excluded = 0
        kind = self.ps.state.kind[i]
        if kind != EXCLUDED:
            rho_half = self.ps.state.rho[i]
            eps = -(self.ps.drho[i] / rho_half) * dt
            rho = self.ps.state.rho_n[i] * (2.0 - eps) / (2.0 + eps)
            if kind == FLUID:
                v_n = self.ps.state.v_n[i]
                v = v_n + dt * self.ps.acc[i]
                excluded = self._finish_fluid(i, self.ps.state.x_n[i] + 0.5 * dt * (v + v_n), v, rho, shift)
            else:
                self._move_boundary(i, shift, tank_v)
                self.ps.state.rho[i] = ti.max(rho, rho0)
        return excluded


@ti.data_oriented
class Verlet(Integrator):
    @ti.kernel
    def step(self, dt: float, shift: float, tank_v: float, euler: ti.i32) -> ti.i32:
        """One Verlet (or Euler) step from the forces at level n; returns how many it excluded."""
        rho0 = self.prm.rho0[None]
        self.clear_exclusions()
        n_new = 0
        ti.loop_config(serialize=self.serial)
        for i in range(self.ps.n):
            kind = self.ps.state.kind[i]
            if kind != EXCLUDED:
                x, v, rho = self.ps.state.x[i], self.ps.state.v[i], self.ps.state.rho[i]
                v_back, rho_back, span = self.ps.state.v_n[i], self.ps.state.rho_n[i], 2.0 * dt
                if euler:
                    v_back, rho_back, span = v, rho, dt
                self.ps.state.x_n[i], self.ps.state.v_n[i], self.ps.state.rho_n[i] = x, v, rho
                rho_new = rho_back + span * self.ps.drho[i]
                if kind == FLUID:
                    f = self.ps.acc[i]
                    n_new += self._finish_fluid(i, x + dt * v + 0.5 * dt * dt * f, v_back + span * f, rho_new,
                                                shift)
                else:
                    self._move_boundary(i, shift, tank_v)
                    self.ps.state.rho[i] = ti.max(rho_new, rho0)
        return n_new
