"""Particle storage: Taichi structure-of-arrays fields, reordered by cell each evaluation.

`state` holds what the neighbour sort permutes (positions, velocities, densities,
the integrator's saved level (n for Symplectic, n - 1 for Verlet), kind and a permanent id); `scratch` is the
sort's buffer.  Per-evaluation results (acc, drho, p, c, cell) are not permuted:
they are recomputed after every sort.
"""

import numpy as np
import taichi as ti
from taichi.lang.util import to_numpy_type

from .scene import FLUID, InitialParticles

EXCLUDED = -1  # a fluid particle taken out of the computation (DualSPHysics' PartsOut)


def state_type(real, extra: tuple[str, ...] = ()):
    """The permuted members; `extra` names more scalars a scheme keeps per particle across
    sorts (DFSPH's two pressures q = p / rho^2)."""
    vec2 = ti.types.vector(2, real)
    return ti.types.struct(x=vec2, v=vec2, rho=real, x_n=vec2, v_n=vec2, rho_n=real,
                           kind=ti.i32, pid=ti.i32, **{name: real for name in extra})


@ti.data_oriented
class Particles:
    def __init__(self, initial: InitialParticles, real, shift: float = 0.0, extra: tuple[str, ...] = ()):
        """`initial` is in the tank frame; the tank starts at world x = tank x + `shift` (S(0));
        `extra`: scalars of the scheme's own in the state (`state_type`), zero at first."""
        self.n = len(initial.x)
        self.n_boundary = initial.n_boundary
        self.n_fluid = initial.n_fluid
        self.extra = extra
        members = state_type(real, extra)
        self.state = members.field(shape=self.n, layout=ti.Layout.SOA)
        self.scratch = members.field(shape=self.n, layout=ti.Layout.SOA)
        self.acc = ti.Vector.field(2, real, self.n)
        self.drho = ti.field(real, self.n)
        self.p = ti.field(real, self.n)
        self.c = ti.field(real, self.n)
        self.inv_rho = ti.field(real, self.n)
        self.cell = ti.field(ti.i32, self.n)  # cell of the particle at sorted index k
        self.cell_unsorted = ti.field(ti.i32, self.n)
        self.dest = ti.field(ti.i32, self.n)
        # Boundary particles keep their tank-frame position by id: x = ref + S(t).
        self.bound_ref = ti.Vector.field(2, real, max(self.n_boundary, 1))
        self.np_real = np.dtype(to_numpy_type(real))
        self.restores = 0
        self.load(initial, shift)

    def load(self, initial: InitialParticles, shift: float):
        """The state of `initial` (tank frame) with the tank at world x = `shift`: at rest."""
        if len(initial.x) != self.n or initial.n_boundary != self.n_boundary:
            raise ValueError("Particles.load: another particle count than these fields hold")
        order = np.argsort(initial.kind == FLUID, kind="stable")  # boundary first
        assert np.all(order == np.arange(self.n)), "scene must list boundary particles first"
        f = self.np_real
        zeros2 = np.zeros((self.n, 2), f)
        x = (initial.x + np.array([shift, 0.0])).astype(f)
        rho = initial.rho.astype(f)
        self.state.from_numpy({
            "x": x, "v": zeros2, "rho": rho,
            "x_n": x, "v_n": zeros2, "rho_n": rho,
            "kind": initial.kind.astype(np.int32), "pid": np.arange(self.n, dtype=np.int32),
            **{name: np.zeros(self.n, f) for name in self.extra}})
        if self.n_boundary:
            self.bound_ref.from_numpy(initial.x[: self.n_boundary].astype(f))
        self.restores += 1  # the neighbour cells no longer match the positions

    def bytes_per_particle(self) -> float:
        """Field memory divided by the particle count (what `summary.json` reports)."""
        fields = [self.state, self.scratch, self.acc, self.drho, self.p, self.c, self.inv_rho,
                  self.cell, self.cell_unsorted, self.dest, self.bound_ref]
        return sum(field_bytes(f) for f in fields) / self.n

    def snapshot(self) -> dict[str, np.ndarray]:
        """The permuted state as numpy arrays, in sorted (memory) order."""
        return self.state.to_numpy()

    def restore(self, data: dict[str, np.ndarray]) -> None:
        self.state.from_numpy(data)
        self.restores += 1  # the neighbour cells no longer match the positions

    def by_id(self) -> dict[str, np.ndarray]:
        """Positions, velocities, densities and kinds ordered by particle id."""
        d = self.state.to_numpy()
        order = np.argsort(d["pid"])
        return {k: d[k][order] for k in ("x", "v", "rho", "kind", "pid")}


def field_bytes(f) -> int:
    """Bytes held by a scalar, vector or struct field."""
    if hasattr(f, "keys"):
        return sum(field_bytes(getattr(f, k)) for k in f.keys)
    per = np.dtype(to_numpy_type(f.dtype)).itemsize * (f.n if hasattr(f, "n") else 1)
    return per * int(np.prod(f.shape))
