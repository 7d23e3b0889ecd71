"""Dense uniform neighbour grid with a counting sort that reorders the particles.

Cells at least the kernel support 2h wide (the solver adds a skin, so that one sort can
serve several evaluations) cover the box the tank sweeps, with one empty cell of padding
all round so the 3 x 3 search never leaves the grid.
Cells are numbered row by row (c = iz * ncx + ix), so the three cells of one
row are contiguous after the sort and a particle visits its neighbours as three
index ranges, one per row (DualSPHysics' cell-ordered layout).

Each sort permutes the particle arrays themselves, so neighbours sit close in
memory.  On CPU the order within a cell is kept (a stable sort: runs are
bit-for-bit repeatable); on GPUs places within a cell are taken with atomics.
Particles outside the box or excluded go to an extra last bin, `out`, that no
neighbour loop visits.

With a periodic x (channel flows) the cells tile [0, period) exactly, an even
number of them at least 2h wide, with no padding along x; the neighbour loops then visit the three cells of a
row one at a time, each with the x shift of its periodic image (`row_segment`).
Without it the loops compile exactly as before: one range per row, no shift.
"""

import math

import taichi as ti

from .particles import EXCLUDED


@ti.data_oriented
class Grid:
    def __init__(self, ps, lo: tuple[float, float], hi: tuple[float, float], cell_size: float,
                 stable: bool = True, serial: bool = False, period_x: float = 0.0):
        """`period_x` > 0: x wraps around [0, period_x) in an even number of columns, at least 4
        (the symmetric pass' two phases of columns need the even count)."""
        self.ps = ps
        self.serial = serial  # run every loop on one thread (small cases on CPU)
        self.period_x = period_x
        self.periodic = period_x > 0.0
        self.segments = 3 if self.periodic else 1  # index ranges per row of the 3 x 3 block
        self.cell_size = self.cell_z = cell_size
        if self.periodic:
            self.ncx = 2 * int(period_x // (2 * cell_size))
            if self.ncx < 4:
                raise ValueError(f"a periodic length of {period_x:g} m holds fewer than 4 cells of {cell_size:g} m")
            self.cell_x = period_x / self.ncx
            self.origin = (0.0, lo[1] - cell_size)
        else:
            self.ncx = int(math.ceil((hi[0] - lo[0]) / cell_size)) + 2
            self.cell_x = cell_size
            self.origin = (lo[0] - cell_size, lo[1] - cell_size)
        self.ncz = int(math.ceil((hi[1] - lo[1]) / cell_size)) + 2
        self.n_cells = self.ncx * self.ncz
        self.out = self.n_cells  # the bin of particles that take no part
        self.stable = stable
        self.count = ti.field(ti.i32, self.n_cells + 1)
        self.fill = ti.field(ti.i32, self.n_cells + 1)
        self.start = ti.field(ti.i32, self.n_cells + 2)  # start[c]..start[c+1]: particles of cell c

    def bytes(self) -> int:
        return 4 * (2 * (self.n_cells + 1) + self.n_cells + 2)

    @ti.func
    def cell_xz(self, x):
        """Integer cell coordinates of a position."""
        return (ti.floor((x[0] - self.origin[0]) / self.cell_x, ti.i32),
                ti.floor((x[1] - self.origin[1]) / self.cell_z, ti.i32))

    @ti.func
    def inside(self, ix, iz) -> bool:
        ok = 1 <= iz < self.ncz - 1
        if ti.static(self.periodic):
            ok = ok and 0 <= ix < self.ncx
        else:
            ok = ok and 1 <= ix < self.ncx - 1
        return ok

    @ti.func
    def wrap(self, x):
        """A position brought back into [0, period) along a periodic x; unchanged otherwise."""
        if ti.static(self.periodic):
            x[0] -= self.period_x * ti.floor(x[0] / self.period_x)
        return x

    @ti.func
    def row_segment(self, ix, iz, k):
        """Segment k < `segments` of row iz of the block around column ix: an index range
        and the x shift that puts those particles' periodic image next to column ix."""
        b0, b1, shift = 0, 0, 0.0
        if ti.static(self.periodic):
            jx = ix + k - 1
            if jx < 0:
                jx += self.ncx
                shift = self.period_x
            elif jx >= self.ncx:
                jx -= self.ncx
                shift = -self.period_x
            c = iz * self.ncx + jx
            b0, b1 = self.start[c], self.start[c + 1]
        else:
            b0, b1 = self.row_range(ix, iz)
        return b0, b1, shift

    @ti.func
    def separation(self, xa, xb, shift):
        """xa - xb for a neighbour found in a segment with that shift."""
        r = xa - xb
        if ti.static(self.periodic):
            r[0] += shift
        return r

    @ti.func
    def row_range(self, ix, iz):
        """Index range of the particles in cells (ix-1..ix+1, iz): one row of the 3 x 3 block."""
        row = iz * self.ncx
        return self.start[row + ix - 1], self.start[row + ix + 2]

    @ti.kernel
    def sort(self):
        """`_sort` as a launch of its own."""
        self._sort()

    @ti.func
    def _sort(self):
        """Counting sort by cell; permutes `self.ps.state` and fills `self.ps.cell` (sorted order).

        Loops over cells run serially: they are short, and on CPU a parallel
        task costs ~0.1 ms to dispatch.  `count` is left at zero for the next sort.
        """
        ti.loop_config(serialize=self.serial)
        for i in range(self.ps.n):
            c = self.out
            if self.ps.state.kind[i] != EXCLUDED:
                ix, iz = self.cell_xz(self.ps.state.x[i])
                if self.inside(ix, iz):
                    c = iz * self.ncx + ix
            self.ps.cell_unsorted[i] = c
            ti.atomic_add(self.count[c], 1)
        ti.loop_config(serialize=True)
        for c in range(self.n_cells + 1):  # exclusive scan; reset the counters
            before = 0
            if c > 0:
                before = self.start[c - 1] + self.fill[c - 1]
            self.start[c] = before
            self.fill[c] = self.count[c]  # keep count[c - 1] for the next iteration
            self.count[c] = 0
        self.start[self.out + 1] = self.ps.n
        ti.loop_config(serialize=True)
        for c in range(self.n_cells + 1):
            self.fill[c] = 0
        if ti.static(self.stable):
            ti.loop_config(serialize=True)
            for i in range(self.ps.n):
                c = self.ps.cell_unsorted[i]
                self.ps.dest[i] = self.start[c] + self.fill[c]
                self.fill[c] += 1
        else:
            for i in range(self.ps.n):
                c = self.ps.cell_unsorted[i]
                self.ps.dest[i] = self.start[c] + ti.atomic_add(self.fill[c], 1)
        ti.loop_config(serialize=self.serial)
        for i in range(self.ps.n):
            k = self.ps.dest[i]
            self.ps.scratch[k] = self.ps.state[i]
            self.ps.cell[k] = self.ps.cell_unsorted[i]
        ti.loop_config(serialize=self.serial)
        for k in range(self.ps.n):
            self.ps.state[k] = self.ps.scratch[k]

    @ti.kernel
    def count_neighbours(self, radius: float, out_count: ti.types.ndarray(), out_idsum: ti.types.ndarray()):
        """For tests: per particle id, the number of others within `radius`, and the sum of their ids."""
        r2max = radius * radius
        ti.loop_config(serialize=self.serial)
        for a in range(self.ps.n):
            ca = self.ps.cell[a]
            if ca != self.out:
                ix, iz = ca % self.ncx, ca // self.ncx
                xa = self.ps.state.x[a]
                n, s = 0, 0
                for dz, k in ti.static(ti.ndrange((-1, 2), self.segments)):
                    b0, b1, shift = self.row_segment(ix, iz + dz, k)
                    for b in range(b0, b1):
                        r = self.separation(xa, self.ps.state.x[b], shift)
                        if b != a and r.dot(r) < r2max:
                            n += 1
                            s += self.ps.state.pid[b]
                out_count[self.ps.state.pid[a]] = n
                out_idsum[self.ps.state.pid[a]] = s
