"""The listed pass (CPU): between sorts, each particle gathers its sums over the partners the last
symmetric traversal listed, in a loop LLVM vectorizes (see `Interaction`'s docstring)."""
import taichi as ti

from ..models import kernels, turbulence
from ..particles import EXCLUDED
from ..scene import FLUID
from .params import C

CHUNK = 256  # particles a worker slot of the listed pass takes at a time


class ListedPass:
    """`Interaction`'s listed pass (a mixin)."""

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
        """The fused pass over the listed pairs, each particle gathering its own sums; with a
        turbulence model, after a first pass that gives every particle its stress."""
        self.clear_reductions()
        if ti.static(models.turbulent):
            self._over_chunks(models, True)
        self._over_chunks(models, False)

    @ti.func
    def _over_chunks(self, models: ti.template(), stress: ti.template()):
        """Every particle's listed sums (or its stress), the chunks taken from the queue by the
        worker slots: one parallel loop."""
        self.next_chunk[None] = 0
        ti.loop_config(serialize=self.serial)
        for _ in range(self.worker_slots):
            consts = self.pair_constants(models)
            begin, end = self._take_chunk()
            while begin < end:
                if ti.static(stress):
                    self.listed_stress_chunk(models, consts, begin, end)
                else:
                    self.listed_chunk(models, consts, begin, end)
                begin, end = self._take_chunk()

    @ti.func
    def listed_stress_chunk(self, models: ti.template(), consts, begin, end):
        """The turbulence stress T (`models.turbulence`) of particles begin, ..., end - 1 from
        their velocity gradient over the listed partners, fluid and wall (0 but for active fluid).
        It reads only positions, velocities and densities, so it may run while no other stage
        writes them; the force pass then reads every particle's T."""
        ps, prm = self.ps, self.prm
        for a in range(begin, end):
            tau = ti.Vector([0.0, 0.0, 0.0])
            if ps.cell[a] != self.grid.out and ps.state.kind[a] == FLUID:
                xa, va = ps.state.x[a], ps.state.v[a]
                grad = self._listed_gradient(models, consts, a, xa, va, 0, 1, self.neighbour_count[a])
                grad += self._listed_gradient(models, consts, a, xa, va, self.max_neighbours - 1, -1,
                                              self.wall_neighbour_count[a])
                tau = turbulence.stress(models.turbulence, grad, prm.cs[None], prm.ci[None], prm.sps_delta[None],
                                        consts[C.H])
            self.tau[a] = tau

    @ti.func
    def _listed_gradient(self, models: ti.template(), consts, a, xa, va, first, step, count):
        """a's velocity gradient over its listed partners in slots first, first + step, ...
        (`count` of them), branch-free as `_listed_run`: the padding (r = 0) and partners
        outside the support are weighted by 0."""
        ps = self.ps
        grad = ti.Matrix.zero(self.real, 2, 2)
        for n in range(count):
            b = a + ti.cast(self.neighbours[a, first + step * n], ti.i32)
            r = xa - ps.state.x[b]
            r2 = r.dot(r)
            inside = ti.select(r2 < consts[C.SUPPORT2] and r2 > 0.0, 1.0, 0.0)
            f = kernels.grad_factor_q(models.kernel, ti.sqrt(r2) * consts[C.INV_H], consts[C.A_H2])
            grad += turbulence.gradient_term(inside * consts[C.M] / ps.state.rho[b] * f, ps.state.v[b] - va, r)
        return grad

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
        if ti.static(models.turbulent):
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
        support2 = consts[C.SUPPORT2]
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
            r2_eta, rho_sum = r2 + consts[C.ETA2], pa[0] + rho_b
            one = 1.0 / (r2_eta * rho_sum * rho_b)
            pb = self._state_of(models, consts, rho_b, one * r2_eta * rho_sum)
            recip = ti.Vector([one * rho_sum * rho_b, one * r2_eta * rho_b])
            mom, cont, flux_a, _, abs_mu = self._pair(models, consts, b, r, r2, fluid_a, fluid_b, va,
                                                      ps.state.v[b], pa, pb, recip, tau_a)
            acc += inside * mom
            drho += inside * (cont - flux_a * pb[3])
            visc_dt = self._larger_magnitude(visc_dt, inside * abs_mu)
        return acc, drho, visc_dt

