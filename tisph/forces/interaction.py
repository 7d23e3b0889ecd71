"""`Interaction`: the fused neighbour pass, its fields and its three traversals."""
import numpy as np
import taichi as ti
from taichi.lang import impl

from ..models import Models, turbulence
from .gather import GatherPass
from .listed import ListedPass
from .pair import PairTerms
from .params import RuntimeParams
from .symmetric import SymmetricPass

CPU_MIN_BLOCK = 512  # the fewest iterations of a range-for Taichi (1.7) gives one CPU thread
MAX_NEIGHBOURS = 40  # listed partners a particle (within 2h + skin: ~19 on average, 26 the most seen)
MAX_OFFSET = 32767  # a listed partner is stored as b - a in 16 bits


@ti.data_oriented
class Interaction(PairTerms, GatherPass, SymmetricPass, ListedPass):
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
        if models.turbulent and self.tau is None:
            self.tau = turbulence.stress_field(self.real, self.ps.n)

    def bytes(self) -> int:
        """Memory of the fields beyond the particles': the turbulence stress, the symmetric pass' buffer."""
        from ..particles import field_bytes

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
        self.clear_reductions()
        turbulent = ti.static(models.turbulent)
        if ti.static(not self.symmetric and not turbulent):
            self._prepare_all(models)
        if ti.static(turbulent):
            self._prepare_and_stress(models)
        if ti.static(self.symmetric):
            self._symmetric(models, not turbulent)
        else:
            self._gather(models)
