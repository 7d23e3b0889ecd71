"""The fused neighbour pass: one loop over each particle's neighbours computes

- continuity (thesis eq. 2.4):  drho_a/dt = sum_b m v_ab . grad W_ab
- momentum (eq. 2.11):          dv_a/dt  = -sum_b m (P_a/(rho_a rho_b) + P_b/(rho_a rho_b) + Pi_ab) grad W_ab + g
- viscosity, one of
  Monaghan (1992) artificial viscosity ("artificial"):
      Pi_ab = -alpha cbar mu_ab / rhobar  if v_ab . r_ab < 0,  mu_ab = h v_ab . r_ab / (r_ab^2 + eta^2)
  Lo & Shao (2002) laminar viscosity ("laminar"):
      + sum_b m 4 nu (r_ab . grad W_ab) / ((rho_a + rho_b)(r_ab^2 + eta^2)) v_ab
- density diffusion between fluid particles, one of
  Molteni & Colagrossi (2009) ("molteni"):
      + delta h cbar sum_b (m / rho_b) psi_ab . grad W_ab,  psi_ab = 2 (rho_b - rho_a) r_ba / (r_ab^2 + eta^2)
  Fourtakas et al. (2019) ("fourtakas"): the same with rho_b - rho_a less its hydrostatic
      part rho0 ((1 + rho0 g (z_a - z_b) / B)^(1/gamma) - 1) (linear EOS: rho0 g (z_a - z_b) / c0^2),
      which the plain term turns into a spurious flux under gravity
- eddy-viscosity turbulence (SPS or mixing length, see `turbulence`): a first pass
  over the neighbours gives each fluid particle its stress T = tau / rho, the fused pass
  adds sum_b m (T_a / rho_a + T_b / rho_b) . grad W_ab
- a uniform body force along x (channel flows)
- the Monaghan & Kos (1999) time-step limits, reduced over fluid particles:
      max |dv/dt|  and  min h / (c_a + max_b |h v_ab . r_ab / (r_ab^2 + eta^2)|).

Dynamic boundary particles (Crespo et al. 2007) get only the continuity sum
over fluid neighbours.  Model choices arrive as compile-time `Models`; numbers
(alpha, delta, ...) are read from `RuntimeParams` fields, so changing them never
recompiles.
"""

import math
from dataclasses import dataclass

import numpy as np
import taichi as ti
from taichi.lang import impl

from . import eos, kernels, turbulence
from .config import Settings
from .particles import EXCLUDED
from .scene import FLUID


ARTIFICIAL, LAMINAR = 0, 1
VISCOSITY = {"artificial": ARTIFICIAL, "laminar": LAMINAR}
NO_DIFFUSION, MOLTENI, FOURTAKAS = 0, 1, 2
CPU_MIN_BLOCK = 512  # the fewest iterations of a range-for Taichi (1.7) gives one CPU thread
MAX_NEIGHBOURS = 40  # listed partners a particle (within 2h + skin: ~19 on average, 26 the most seen)
MAX_OFFSET = 32767  # a listed partner is stored as b - a in 16 bits
LANES = 4  # a fluid particle's fluid partners are padded to a multiple of this (one AVX2 register of f64)
CHUNK = 256  # particles a worker slot of the listed pass takes at a time
DIFFUSION = {"none": NO_DIFFUSION, "molteni": MOLTENI, "fourtakas": FOURTAKAS}


@ti.func
def _larger(x, y):
    """max(x, y) as one x86 maxsd: ti.max also orders NaNs, which costs two more instructions
    a call in the pair loop (a NaN here has already failed the run)."""
    return ti.select(x > y, x, y)


@dataclass(frozen=True)
class Models:
    """Compile-time model switches (hashable: each combination compiles once)."""

    kernel: int = kernels.WENDLAND
    eos: int = eos.TAIT
    gamma_is_7: bool = True
    viscosity: int = ARTIFICIAL
    density_diffusion: int = MOLTENI
    turbulence: int = turbulence.NO_TURBULENCE

    @classmethod
    def from_settings(cls, s: Settings) -> "Models":
        return cls(kernel=kernels.BY_NAME[s["physics.kernel"]], eos=eos.BY_NAME[s["physics.eos"]],
                   gamma_is_7=s["physics.gamma"] == 7.0,
                   viscosity=VISCOSITY[s["physics.viscosity"]],
                   density_diffusion=DIFFUSION[s["physics.density_diffusion"]],
                   turbulence=turbulence.BY_NAME[s["physics.turbulence"]])


@ti.data_oriented
class RuntimeParams:
    """Numbers the kernels read from 0-D fields: a slider may change them between steps."""

    NAMES = ("h", "m", "rho0", "c0", "gamma", "g", "g_x", "alpha", "alpha_bound", "nu", "delta", "eta2",
             "rho_min", "rho_max", "cs", "ci", "sps_delta")

    def __init__(self, real):
        for name in self.NAMES:
            setattr(self, name, ti.field(real, ()))
        # 1/h, set with h: the kernels read it from memory, so that fast math cannot turn the
        # pair loop's products by 1/h^4 back into a division per pair (it did: one of three)
        self.inv_h = ti.field(real, ())

    def set(self, **values: float) -> None:
        for name, value in values.items():
            getattr(self, name)[None] = value
        if "h" in values:
            self.inv_h[None] = 1.0 / values["h"]

    def get(self, name: str) -> float:
        return float(getattr(self, name)[None])


@ti.data_oriented
class Interaction:
    """Holds the reductions of one evaluation; `evaluate` is the fused pass.

    Two ways through the pairs, with the same pair physics (`_pair`):
    - gather (GPUs): every particle sums over all its neighbours, one thread each;
    - symmetric (CPU, `symmetric=True`): each pair is evaluated once and written to both
      particles.  Cell columns are processed in two phases (even columns, then odd), one
      task per column; a particle of column ix meets the later particles of its own cell,
      the cell above, and the three cells of column ix + 1, so a task writes only columns
      ix and ix + 1 and no two tasks of a phase touch the same particle: no atomics.
      This halves the pair work (measured 1.9x on the force pass at dp = 0.008).

    On CPU every parallel loop costs a hand-over to Taichi's thread pool, measured at
    0.1-0.4 ms on a 2-core VM (as much as the pairs of 5,000 particles), so the symmetric
    evaluation is one parallel loop: its worker slots take the columns of phase 0 from a
    counter (each also computes the equation of state of its columns and clears their
    sums), then take the columns of phase 1 (each also finishing the particles no later
    task writes: body force, time-step reductions).  A phase-1 column waits only for its
    two phase-0 neighbours, not for the whole phase: a barrier there kept 8-15% of the
    threads' time spinning.  Taichi gives each CPU thread a block of at least 512
    iterations, so there are 512 slots per thread, and a slot that finds the counter
    spent does nothing.  A slot waits only once the phase-0 queue is empty, when every
    phase-0 column is taken and being run: it cannot deadlock, on one thread or many.

    The neighbour list (CPU, `list_radius` > 0): an evaluation that traverses the cells
    also lists each particle's partners within `list_radius` (2h + the cells' skin), and
    `evaluate(models, listed=True)` then visits only those.  The solver asks for it while the
    cells of the last sort hold, which bounds the drift of every pair by the skin: no pair
    can have come within 2h unlisted.  In a developed flow a third of the ~30 candidates a
    particle tests in the cells lie inside 2h, in no order the CPU can predict; the list
    removes those tests.  The listed pass is a gather (every pair twice, once from each
    side), because a loop that writes only to its own particle is one LLVM vectorizes: four
    partners at a time in AVX2, with the equation of state of each partner computed in the
    loop rather than loaded.  A particle's fluid partners fill its slots from the first,
    padded with itself (r = 0, masked out) to a multiple of `LANES`, and its wall partners
    fill them from the last, so that each listed loop knows the kinds of its pairs at
    compile time.
    """

    def __init__(self, ps, grid, prm: RuntimeParams, real, serial: bool = False, symmetric: bool = False,
                 list_radius: float = 0.0):
        self.ps, self.grid, self.prm = ps, grid, prm
        self.serial = serial
        self.symmetric = symmetric
        self.real = real
        self.real_bits = ti.i64 if real == ti.f64 else ti.i32  # an integer type as wide as `real`
        self.acc_max = ti.field(real, ())
        self.dt_cv_min = ti.field(real, ())
        self.v_max = ti.field(real, ())  # max |v| of the fluid: how far it can move in a stage
        self.tau = None  # T = tau / rho (xx, xz, zz) per particle, allocated with a turbulence model
        # symmetric pass: max |mu_ab| per particle, and the columns of each phase
        self.visc_dt = ti.field(real, ps.n) if symmetric else None
        if grid.periodic:
            assert grid.ncx % 2 == 0, "the symmetric pass needs an even number of periodic columns"
            self.first_column, last = 0, grid.ncx - 1
        else:
            self.first_column, last = 1, grid.ncx - 2
        self.columns = tuple((last - self.first_column - phase) // 2 + 1 for phase in range(2))
        if symmetric:
            if impl.current_cfg().arch != ti.cpu:
                raise ValueError("the symmetric pair pass runs on CPU only (its phases wait on each other)")
            self.next_column = ti.field(ti.i32, 2)  # the two phases' queues
            # evaluations so far, and how many times each phase-0 column has been finished: equal
            # once it is done in this evaluation (compared for equality, so a wrap-around is harmless)
            self.evaluation = ti.field(ti.i32, ())
            self.column_done = ti.field(ti.i32, grid.ncx)
            self.worker_slots = CPU_MIN_BLOCK * max(1, impl.current_cfg().cpu_max_num_threads)
        self.listing = symmetric and list_radius > 0.0
        assert not (self.listing and grid.periodic), "a periodic x has no neighbour list (no skin)"
        self.list_radius2 = list_radius * list_radius
        self.max_neighbours, self.max_offset = MAX_NEIGHBOURS, MAX_OFFSET  # read here: tests lower them
        self.neighbours = self.neighbour_count = self.wall_neighbour_count = None
        self.has_list = False  # the last traversal listed every pair within list_radius
        if self.listing:  # a particle's partners as b - a; more than max_neighbours overflow
            self.neighbours = ti.field(ti.i16, (ps.n, self.max_neighbours))
            self.neighbour_count = ti.field(ti.i32, ps.n)  # fluid partners and padding, in the slots from the first
            self.wall_neighbour_count = ti.field(ti.i32, ps.n)  # wall partners, in the slots from the last
            self.list_overflow = ti.field(ti.i32, ())  # the last traversal could not list every pair
            self.next_chunk = ti.field(ti.i32, ())  # the listed passes' queue of particle chunks

    def allocate_for(self, models: Models) -> None:
        """Allocate what `models` needs beyond the base fields (once; never freed)."""
        if models.turbulence != turbulence.NO_TURBULENCE and self.tau is None:
            self.tau = ti.Vector.field(3, self.real, self.ps.n)

    def bytes(self) -> int:
        """Memory of the fields beyond the particles': the turbulence stress, the symmetric pass' buffer."""
        from .particles import field_bytes

        return sum(field_bytes(f) for f in (self.tau, self.visc_dt, self.neighbours, self.neighbour_count,
                                            self.wall_neighbour_count) if f is not None)

    def listed_partners(self):
        """(fluid partners, wall partners) of each particle in the last list, as arrays (the
        padding left out)."""
        slots = self.neighbours.to_numpy()
        fluid = self.neighbour_count.to_numpy()
        padding = ((np.arange(self.max_neighbours)[None, :] < fluid[:, None]) & (slots == 0)).sum(axis=1)
        return fluid - padding, self.wall_neighbour_count.to_numpy()

    def evaluate(self, models: Models, listed: bool = False) -> None:
        """The fused pass.  `listed`: visit the pairs the last traversal listed, not the cells
        (the caller vouches that they still hold: see the class docstring)."""
        if listed and not self.has_list:
            raise ValueError("no neighbour list to visit: the last traversal did not make one")
        if listed:
            self._evaluate_listed(models)
            return
        self._evaluate(models)
        if self.listing:  # read once a traversal, not every evaluation
            self.has_list = self.list_overflow[None] == 0

    @ti.kernel
    def _evaluate(self, models: ti.template()):
        ps = self.ps
        self.clear_reductions()
        turbulent = ti.static(models.turbulence != turbulence.NO_TURBULENCE)
        if ti.static(not self.symmetric and not turbulent):
            self._prepare_all(models)
        if ti.static(turbulent):
            self._prepare_and_stress(models)
        if ti.static(self.symmetric):
            for phase in ti.static(range(2)):
                self.next_column[phase] = 0
            self.evaluation[None] += 1
            if ti.static(self.listing):
                self.list_overflow[None] = 0
                ti.loop_config(serialize=True)  # ~20 us: no hand-over to the thread pool
                for a in range(ps.n):
                    self.neighbour_count[a], self.wall_neighbour_count[a] = 0, 0
            ti.loop_config(serialize=self.serial)
            for _ in range(self.worker_slots):
                self._worker(models, not turbulent)
            ti.loop_config(serialize=True)
            for _ in range(1):  # what no phase-1 task finishes: the first column, the particles outside
                if ti.static(not self.grid.periodic):
                    self._finish_column(self.first_column)
                for a in range(self.grid.start[self.grid.out], ps.n):
                    ps.acc[a] = ti.Vector([0.0, 0.0])
                    ps.drho[a] = 0.0
        else:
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
    def clear_reductions(self):
        self.acc_max[None] = 0.0
        self.dt_cv_min[None] = 1e30
        self.v_max[None] = 0.0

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
        """The numbers every pair needs, read once per particle: the pair loops store to fields,
        so the compiler would otherwise reload them (and redo the divisions) for every pair."""
        prm = self.prm
        h, inv_h = prm.h[None], prm.inv_h[None]
        rho0 = prm.rho0[None]
        return ti.Vector([h, prm.m[None], prm.eta2[None], inv_h,
                          kernels.normalisation_from_inv_h(models.kernel, inv_h) * inv_h * inv_h, 4.0 * h * h,
                          prm.alpha[None], prm.alpha_bound[None], prm.nu[None], prm.delta[None] * h,
                          rho0, 1.0 / rho0, prm.c0[None], prm.gamma[None]])

    @ti.func
    def _stored(self, b):
        """(rho, P, c, 1/rho) of particle b as this evaluation's equation of state stored them."""
        ps = self.ps
        return ti.Vector([ps.state.rho[b], ps.p[b], ps.c[b], ps.inv_rho[b]])

    @ti.func
    def _state_of(self, models: ti.template(), consts, rho, inv_rho):
        """(rho, P, c, 1/rho) at density rho, computed (the listed pass: cheaper than loading)."""
        p, c = eos.pressure_and_sound_of_ratio(models.eos, models.gamma_is_7, rho * consts[11], consts[10],
                                               consts[12], consts[13])
        return ti.Vector([rho, p, c, inv_rho])

    @ti.func
    def _reciprocals(self, consts, r2, pa, pb):
        """(1 / (r^2 + eta^2), 1 / (rho_a + rho_b)) of a pair, by two divisions."""
        return ti.Vector([1.0 / (r2 + consts[2]), 1.0 / (pa[0] + pb[0])])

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
        h, m, inv_h, a_h2 = consts[0], consts[1], consts[3], consts[4]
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
        wall_factor = 1.0 if both else consts[7]
        pi_ab = 0.0
        if ti.static(models.viscosity == ARTIFICIAL):  # only approaching pairs, without a branch:
            # in a developed flow the sign of v_ab . r_ab is a coin toss the CPU mispredicts
            mu_approach = h * ti.min(dvr, 0.0) * inv_r2
            pi_ab = -2.0 * consts[6] * wall_factor * cbar * mu_approach * inv_rho_sum
        mom = -(m * (p_a + pb[1]) * inv_rho_a * inv_rho_b + m * pi_ab) * f * r
        if ti.static(models.viscosity == LAMINAR):
            mom += 4.0 * m * consts[8] * wall_factor * r2 * f * inv_r2 * inv_rho_sum * dv
        if ti.static(models.turbulence != turbulence.NO_TURBULENCE):  # walls carry T = 0
            mom += m * f * turbulence.dot(tau_a + self.tau[b] * inv_rho_b, r)
        flux_a, flux_b = 0.0, 0.0
        if ti.static(models.density_diffusion != NO_DIFFUSION):
            if both:  # psi_ab . grad W_ab = -2 (rho_b - rho_a) r^2 F / (r^2 + eta^2)
                drho_ba = rho_b - rho_a
                drho_ab = -drho_ba
                if ti.static(models.density_diffusion == FOURTAKAS):
                    rho0_g, c0, gamma = prm.rho0[None] * prm.g[None], prm.c0[None], prm.gamma[None]
                    drho_ba -= self._hydrostatic_difference(models, r[1], rho0_g, c0, gamma)
                    drho_ab -= self._hydrostatic_difference(models, -r[1], rho0_g, c0, gamma)
                scale = consts[9] * cbar * m * 2.0 * r2 * f * inv_r2
                flux_a, flux_b = scale * drho_ba, scale * drho_ab
        return mom, cont, flux_a, flux_b, ti.abs(mu)

    # -- the symmetric pass (CPU) -----------------------------------------------
    @ti.func
    def _worker(self, models: ti.template(), prepare: ti.template()):
        """One worker slot: phase-0 columns while any is left, then phase-1 columns.

        A phase-1 column ix waits only for the phase-0 columns ix - 1 and ix + 1, the only
        tasks that write columns ix and ix + 1 before it; they were all taken before any
        phase-1 column was, so the wait ends, on one thread or many.  `prepare`: phase-0
        column ix first computes the equation of state of columns ix and ix + 1 (the only
        ones its pairs read) and clears their sums.  The phases are a loop, not unrolled, so
        that the pair code compiles once.
        """
        evaluation = self.evaluation[None]
        for phase in range(2):
            n_columns = self.columns[0] if phase == 0 else self.columns[1]
            column = ti.atomic_add(self.next_column[phase], 1)
            while column < n_columns:
                ix = self.first_column + phase + 2 * column
                if ti.static(prepare):
                    if phase == 0:
                        self._prepare_column(models, ix)
                        self._prepare_column(models, self._right_of(ix))
                if phase == 1:
                    self._wait_for_column(ix - 1, evaluation)
                    self._wait_for_column(self._right_of(ix), evaluation)
                self._column(models, ix)
                if phase == 0:
                    ti.atomic_add(self.column_done[ix], 1)  # atomic: not moved before the pairs' stores
                else:  # columns ix and ix + 1 are complete: every task that writes them has run
                    self._finish_column(ix)
                    self._finish_column(self._right_of(ix))
                column = ti.atomic_add(self.next_column[phase], 1)

    @ti.func
    def _wait_for_column(self, ix, evaluation):
        """Wait until phase-0 column ix is done in this evaluation, if there is one (not past the last)."""
        if ix >= self.first_column and ix < self.first_column + 2 * self.columns[0]:
            while ti.atomic_add(self.column_done[ix], 0) != evaluation:  # an atomic read: never hoisted
                pass

    @ti.func
    def _right_of(self, ix):
        jx = ix + 1
        if ti.static(self.grid.periodic):
            if jx == self.grid.ncx:
                jx = 0
        return jx

    @ti.func
    def _prepare_column(self, models: ti.template(), ix):
        """The equation of state of every particle of column ix (`_prepare`)."""
        grid = self.grid
        for iz in range(1, grid.ncz - 1):
            c = iz * grid.ncx + ix
            for i in range(grid.start[c], grid.start[c + 1]):
                self._prepare(models, i)

    @ti.func
    def _finish_column(self, ix):
        """`_finish` for the fluid particles of column ix, reduced over the column first."""
        ps, grid = self.ps, self.grid
        body, h = self._body_and_h()
        column = self._no_shares()
        for iz in range(1, grid.ncz - 1):
            c = iz * grid.ncx + ix
            for a in range(grid.start[c], grid.start[c + 1]):
                if ps.state.kind[a] == FLUID:
                    acc, shares = self._finished(ps.acc[a], self.visc_dt[a], ps.c[a], ps.state.v[a], body, h)
                    ps.acc[a] = acc
                    if ti.static(self.listing):
                        self._pad_list(a)
                    column = self._fold(column, shares)
        self._reduce(column)

    @ti.func
    def _column(self, models: ti.template(), ix):
        """Every pair of the half stencil of column ix's particles, from the cells."""
        ps, grid = self.ps, self.grid
        ncx = grid.ncx
        consts = self.pair_constants(models)
        jx, shift = ix + 1, 0.0  # the column to the right, and its periodic image shift
        if ti.static(grid.periodic):
            if jx == ncx:
                jx, shift = 0, -grid.period_x
        for iz in range(1, grid.ncz - 1):
            c = iz * ncx + ix
            for a in range(grid.start[c], grid.start[c + 1]):
                pa = self._stored(a)
                tau_a = ti.Vector([0.0, 0.0, 0.0])
                if ti.static(models.turbulence != turbulence.NO_TURBULENCE):
                    tau_a = self.tau[a] * pa[3]
                fluid_a = ps.state.kind[a] == FLUID
                xa, va = ps.state.x[a], ps.state.v[a]
                # (summing a's terms in registers instead measured slower: 1.4x against 1.5-1.8x)
                self._pairs_of(models, consts, a, xa, va, pa, fluid_a, tau_a, a + 1, grid.start[c + 1], 0.0)
                above = c + ncx
                self._pairs_of(models, consts, a, xa, va, pa, fluid_a, tau_a, grid.start[above],
                               grid.start[above + 1], 0.0)
                for dz in ti.static(range(-1, 2)):
                    right = (iz + dz) * ncx + jx
                    self._pairs_of(models, consts, a, xa, va, pa, fluid_a, tau_a, grid.start[right],
                                   grid.start[right + 1], shift)

    @ti.func
    def _pairs_of(self, models: ti.template(), consts, a, xa, va, pa, fluid_a, tau_a, b0, b1, shift):
        """Particle a (rho, p, c, 1/rho in `pa`) with particles b0..b1 - 1, each pair written to both."""
        ps = self.ps
        support2 = consts[5]
        for b in range(b0, b1):
            r = self.grid.separation(xa, ps.state.x[b], shift)
            r2 = r.dot(r)
            if ti.static(self.listing):
                if r2 < self.list_radius2:
                    fluid_b = ps.state.kind[b] == FLUID
                    if fluid_a or fluid_b:
                        self._list_both(a, b, fluid_a, fluid_b)
                    if r2 < support2:
                        self._both(models, consts, a, b, r, r2, va, pa, fluid_a, fluid_b, tau_a)
            elif r2 < support2:
                self._both(models, consts, a, b, r, r2, va, pa, fluid_a, ps.state.kind[b] == FLUID, tau_a)

    @ti.func
    def _list_both(self, a, b, fluid_a, fluid_b):
        """List b as a partner of a and a as one of b (no two tasks of a phase touch the same
        particle, so plain writes do)."""
        offset = b - a
        if ti.abs(offset) <= self.max_offset:
            self._append(a, offset, fluid_b)
            self._append(b, -offset, fluid_a)
        else:
            self.list_overflow[None] = 1  # every writer writes 1: no atomic needed

    @ti.func
    def _append(self, i, offset, fluid_partner):
        """Fluid partners into i's slots from the first, wall partners from the last."""
        n_fluid, n_walls = self.neighbour_count[i], self.wall_neighbour_count[i]
        if n_fluid + n_walls < self.max_neighbours:
            slot = n_fluid if fluid_partner else self.max_neighbours - 1 - n_walls
            self.neighbours[i, slot] = ti.cast(offset, ti.i16)
        else:
            self.list_overflow[None] = 1
        if fluid_partner:
            self.neighbour_count[i] = n_fluid + 1
        else:
            self.wall_neighbour_count[i] = n_walls + 1

    @ti.func
    def _pad_list(self, a):
        """Pad fluid particle a's fluid partners with a itself (r = 0, masked out of the sums) to a
        multiple of LANES, where the slots allow: the vectorized loop then has no remainder."""
        n_fluid, n_walls = self.neighbour_count[a], self.wall_neighbour_count[a]
        while n_fluid % LANES != 0 and n_fluid + n_walls < self.max_neighbours:
            self.neighbours[a, n_fluid] = ti.cast(0, ti.i16)
            n_fluid += 1
        self.neighbour_count[a] = n_fluid

    @ti.func
    def _both(self, models: ti.template(), consts, a, b, r, r2, va, pa, fluid_a, fluid_b, tau_a):
        """The pair (a, b) inside the support, written to both particles if a or b is fluid."""
        ps = self.ps
        if fluid_a or fluid_b:
            pb = self._stored(b)
            mom, cont, flux_a, flux_b, abs_mu = self._pair(models, consts, b, r, r2, fluid_a, fluid_b, va,
                                                           ps.state.v[b], pa, pb, self._reciprocals(consts, r2, pa, pb),
                                                           tau_a)
            ps.drho[a] = ps.drho[a] + cont - flux_a * pb[3]  # plain writes: no atomics
            ps.drho[b] = ps.drho[b] + cont - flux_b * pa[3]
            if fluid_a:
                ps.acc[a] = ps.acc[a] + mom
                self.visc_dt[a] = _larger(abs_mu, self.visc_dt[a])
            if fluid_b:
                ps.acc[b] = ps.acc[b] - mom
                self.visc_dt[b] = _larger(abs_mu, self.visc_dt[b])

    # -- the neighbour list and the listed gather pass (CPU) ----------------------
    @ti.func
    def _take_chunk(self):
        """The next CHUNK particles from the queue, as (begin, end); begin == end once it is spent.

        Taichi splits a CPU range-for over particles into one even share per thread, and the
        particles, sorted by cell row, cost unevenly (the rows above the water hold only
        walls): a queue keeps both threads busy."""
        begin = ti.min(ti.atomic_add(self.next_chunk[None], 1) * CHUNK, self.ps.n)
        return begin, ti.min(begin + CHUNK, self.ps.n)

    @ti.kernel
    def _evaluate_listed(self, models: ti.template()):
        """The fused pass over the listed pairs, each particle gathering its own sums."""
        self.clear_reductions()
        self.next_chunk[None] = 0
        if ti.static(models.turbulence != turbulence.NO_TURBULENCE):
            self._prepare_and_stress(models)
        ti.loop_config(serialize=self.serial)
        for _ in range(self.worker_slots):
            consts = self.pair_constants(models)
            begin, end = self._take_chunk()
            while begin < end:
                self.listed_chunk(models, consts, begin, end)
                begin, end = self._take_chunk()

    @ti.func
    def listed_chunk(self, models: ti.template(), consts, begin, end):
        """The listed sums of particles begin, ..., end - 1, their time-step shares reduced over
        the chunk before they reach the fields: three atomics a chunk, not three a particle."""
        shares = self._no_shares()
        for a in range(begin, end):
            shares = self._fold(shares, self._listed_sums(models, consts, a))
        self._reduce(shares)

    @ti.func
    def _listed_sums(self, models: ti.template(), consts, a):
        """Particle a's acceleration and density rate over its listed partners; it also stores
        its own equation of state, for the probes and pictures that read P.  Returns a's share
        of the time-step reductions (see `_finished`; neutral for a particle that is not fluid)."""
        ps = self.ps
        kind_a = ps.state.kind[a]
        active = ps.cell[a] != self.grid.out and kind_a != EXCLUDED
        rho_a = ps.state.rho[a]
        pa = self._state_of(models, consts, rho_a, 1.0 / rho_a)
        if active:
            ps.p[a], ps.c[a], ps.inv_rho[a] = pa[1], pa[2], pa[3]
        tau_a = ti.Vector([0.0, 0.0, 0.0])
        if ti.static(models.turbulence != turbulence.NO_TURBULENCE):
            tau_a = self.tau[a] * pa[3]
        xa, va = ps.state.x[a], ps.state.v[a]
        acc = ti.Vector([0.0, 0.0])
        drho = 0.0
        shares = self._no_shares()
        if active and kind_a == FLUID:
            acc, drho, visc_dt = self._listed_run(models, consts, a, xa, va, pa, True, True, tau_a, 0, 1,
                                                  self.neighbour_count[a])
            if self.wall_neighbour_count[a] > 0:
                acc_w, drho_w, visc_w = self._listed_run(models, consts, a, xa, va, pa, True, False, tau_a,
                                                         self.max_neighbours - 1, -1, self.wall_neighbour_count[a])
                acc, drho, visc_dt = acc + acc_w, drho + drho_w, ti.max(visc_dt, visc_w)
            body, h = self._body_and_h()
            acc, shares = self._finished(acc, visc_dt, pa[2], va, body, h)
        elif active:
            _, drho, _ = self._listed_run(models, consts, a, xa, va, pa, False, True, tau_a, 0, 1,
                                          self.neighbour_count[a])
        ps.acc[a] = acc
        ps.drho[a] = drho
        return shares

    @ti.func
    def _larger_magnitude(self, x, y):
        """max(x, y) of x, y >= 0 (or a NaN from abs(), which wins) compared as integers: the bits
        of such floats order as their values do.  LLVM vectorizes an integer maximum in a loop; a
        floating-point one it does not, since Taichi's fast math does not promise the absence of NaNs."""
        return ti.bit_cast(ti.max(ti.bit_cast(x, self.real_bits), ti.bit_cast(y, self.real_bits)), self.real)

    @ti.func
    def _listed_run(self, models: ti.template(), consts, a, xa, va, pa, fluid_a: ti.template(),
                    fluid_b: ti.template(), tau_a, first, step, count):
        """a's sums over its listed partners in slots first, first + step, ... (`count` of them).

        Branch-free, so that LLVM vectorizes it: a partner outside the support, or the
        padding (a itself, r = 0), is weighted by 0."""
        ps = self.ps
        support2 = consts[5]
        acc = ti.Vector([0.0, 0.0])
        drho, visc_dt = 0.0, 0.0
        for n in range(count):
            b = a + ti.cast(self.neighbours[a, first + step * n], ti.i32)
            r = xa - ps.state.x[b]
            r2 = r.dot(r)
            inside = ti.select(r2 < support2 and r2 > 0.0, 1.0, 0.0)
            # one division for 1 / rho_b, 1 / (r^2 + eta^2) and 1 / (rho_a + rho_b): a packed division
            # costs as much as a gather here (3.4 against 3.0 ns, docs/benchmarks.md)
            rho_b = ps.state.rho[b]
            r2_eta, rho_sum = r2 + consts[2], pa[0] + rho_b
            one = 1.0 / (r2_eta * rho_sum * rho_b)
            pb = self._state_of(models, consts, rho_b, one * r2_eta * rho_sum)
            recip = ti.Vector([one * rho_sum * rho_b, one * r2_eta * rho_b])
            mom, cont, flux_a, _, abs_mu = self._pair(models, consts, b, r, r2, fluid_a, fluid_b, va,
                                                      ps.state.v[b], pa, pb, recip, tau_a)
            acc += inside * mom
            drho += inside * (cont - flux_a * pb[3])
            visc_dt = self._larger_magnitude(visc_dt, inside * abs_mu)
        return acc, drho, visc_dt

    # -- the gather pass (GPUs) -----------------------------------------------
    @ti.func
    def _boundary_sum(self, models: ti.template(), a, ca):
        """DBC: a boundary particle's density rate, from its fluid neighbours only."""
        x, v, kind = ti.static(self.ps.state.x, self.ps.state.v, self.ps.state.kind)
        consts = self.pair_constants(models)
        m, inv_h, a_h2, support2 = consts[1], consts[3], consts[4], consts[5]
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
        h, m, inv_h, a_h2, support2 = consts[0], consts[1], consts[3], consts[4], consts[5]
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
                    grad += (m * self.ps.inv_rho[b] * f) * (v[b] - va).outer_product(r)
        return turbulence.stress(models.turbulence, grad, prm.cs[None], prm.ci[None], prm.sps_delta[None], h)

    @ti.func
    def _fluid_sums(self, models: ti.template(), a, ca):
        """A fluid particle's acceleration and density rate over all its neighbours.

        The self-pair (r = 0) is skipped: it adds nothing, but F(0) / (0 + eta^2) terms need not be formed.
        """
        ps = self.ps
        consts = self.pair_constants(models)
        support2 = consts[5]
        xa, va, pa = ps.state.x[a], ps.state.v[a], self._stored(a)
        tau_a = ti.Vector([0.0, 0.0, 0.0])
        if ti.static(models.turbulence != turbulence.NO_TURBULENCE):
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

    @ti.func
    def _hydrostatic_difference(self, models: ti.template(), z_ab, rho0_g, c0, gamma):
        """rho_b - rho_a of still water for z_a - z_b = z_ab (Fourtakas et al. 2019)."""
        rho0 = self.prm.rho0[None]
        result = 0.0
        if ti.static(models.eos == eos.TAIT):
            b = c0 * c0 * rho0 / gamma
            result = rho0 * (ti.pow(1.0 + rho0_g * z_ab / b, 1.0 / gamma) - 1.0)
        else:
            result = rho0_g * z_ab / (c0 * c0)
        return result

    def time_step(self, cfl: float) -> float:
        """dt = CFL min(sqrt(h / max|F|), min h / (c + visc)) (Monaghan & Kos 1999)."""
        h = self.prm.get("h")
        acc_max = self.acc_max[None]
        dt_f = math.sqrt(h / acc_max) if acc_max > 0 else float("inf")
        return cfl * min(dt_f, float(self.dt_cv_min[None]))
