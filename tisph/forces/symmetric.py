"""The symmetric traversal (CPU): each pair evaluated once and written to both particles, cell
columns in two phases so that no two tasks write the same particle; it also lists each
particle's partners for the listed pass.  See `Interaction`'s docstring."""
import taichi as ti

from ..scene import FLUID
from .pair import _larger
from .params import C

LANES = 4  # a fluid particle's fluid partners are padded to a multiple of this (one AVX2 register of f64)


class SymmetricPass:
    """`Interaction`'s symmetric traversal and the listing (a mixin)."""

    @ti.func
    def _symmetric(self, models: ti.template(), prepare: ti.template()):
        """The worker slots through both phases, then what no phase-1 task finishes."""
        ps = self.ps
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
            self._worker(models, prepare)
        ti.loop_config(serialize=True)
        for _ in range(1):  # what no phase-1 task finishes: the first column, the particles outside
            if ti.static(not self.grid.periodic):
                self._finish_column(self.first_column)
            for a in range(self.grid.start[self.grid.out], ps.n):
                ps.acc[a] = ti.Vector([0.0, 0.0])
                ps.drho[a] = 0.0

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
                if ti.static(models.turbulent):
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
        support2 = consts[C.SUPPORT2]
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

