"""The fused neighbour pass: one loop over each particle's neighbours computes

- continuity (thesis eq. 2.4):  drho_a/dt = sum_b m v_ab . grad W_ab
- momentum (eq. 2.11):          dv_a/dt  = -sum_b m (P_a/(rho_a rho_b) + P_b/(rho_a rho_b) + Pi_ab) grad W_ab + g
- Monaghan (1992) artificial viscosity:
      Pi_ab = -alpha cbar mu_ab / rhobar  if v_ab . r_ab < 0,  mu_ab = h v_ab . r_ab / (r_ab^2 + eta^2)
- Molteni & Colagrossi (2009) density diffusion, fluid-fluid pairs:
      + delta h cbar sum_b (m / rho_b) psi_ab . grad W_ab,  psi_ab = 2 (rho_b - rho_a) r_ba / (r_ab^2 + eta^2)
- the Monaghan & Kos (1999) time-step limits, reduced over fluid particles:
      max |dv/dt|  and  min h / (c_a + max_b |h v_ab . r_ab / (r_ab^2 + eta^2)|).

Dynamic boundary particles (Crespo et al. 2007) get only the continuity sum
over fluid neighbours.  Model choices arrive as compile-time `Models`; numbers
(alpha, delta, ...) are read from `RuntimeParams` fields, so changing them never
recompiles.
"""

from dataclasses import dataclass

import taichi as ti

from . import eos, kernels
from .config import Settings
from .particles import EXCLUDED
from .scene import FLUID


@dataclass(frozen=True)
class Models:
    """Compile-time model switches (hashable: each combination compiles once)."""

    kernel: int = kernels.WENDLAND
    eos: int = eos.TAIT
    gamma_is_7: bool = True
    density_diffusion: bool = True

    @classmethod
    def from_settings(cls, s: Settings) -> "Models":
        return cls(kernel=kernels.BY_NAME[s["physics.kernel"]], eos=eos.BY_NAME[s["physics.eos"]],
                   gamma_is_7=s["physics.gamma"] == 7.0,
                   density_diffusion=s["physics.density_diffusion"] == "molteni")


@ti.data_oriented
class RuntimeParams:
    """Numbers the kernels read from 0-D fields: a slider may change them between steps."""

    NAMES = ("h", "m", "rho0", "c0", "gamma", "g", "alpha", "alpha_bound", "delta", "eta2",
             "rho_min", "rho_max")

    def __init__(self, real):
        for name in self.NAMES:
            setattr(self, name, ti.field(real, ()))

    def set(self, **values: float) -> None:
        for name, value in values.items():
            getattr(self, name)[None] = value

    def get(self, name: str) -> float:
        return float(getattr(self, name)[None])


@ti.data_oriented
class Interaction:
    """Holds the reductions of one evaluation; `evaluate` is the fused pass."""

    def __init__(self, ps, grid, prm: RuntimeParams, real, serial: bool = False):
        self.ps, self.grid, self.prm = ps, grid, prm
        self.serial = serial
        self.acc_max = ti.field(real, ())
        self.dt_cv_min = ti.field(real, ())

    @ti.kernel
    def evaluate(self, models: ti.template()):
        h, m, rho0, c0, gamma = self.prm.h[None], self.prm.m[None], self.prm.rho0[None], self.prm.c0[None], self.prm.gamma[None]
        self.acc_max[None] = 0.0
        self.dt_cv_min[None] = 1e30
        ti.loop_config(serialize=self.serial)
        for i in range(self.ps.n):  # pressure and sound speed once per particle
            self.ps.p[i], self.ps.c[i] = eos.pressure_and_sound(models.eos, models.gamma_is_7, self.ps.state.rho[i],
                                                      rho0, c0, gamma)
        ti.loop_config(serialize=self.serial)
        for a in range(self.ps.n):
            ca = self.ps.cell[a]
            kind_a = self.ps.state.kind[a]
            acc = ti.Vector([0.0, 0.0])
            drho = 0.0
            if ca != self.grid.out and kind_a != EXCLUDED:
                fluid_a = kind_a == FLUID
                xa, va, rho_a, p_a, c_a = self.ps.state.x[a], self.ps.state.v[a], self.ps.state.rho[a], self.ps.p[a], self.ps.c[a]
                alpha, alpha_bound, delta, eta2 = self.prm.alpha[None], self.prm.alpha_bound[None], self.prm.delta[None], self.prm.eta2[None]
                support2 = 4.0 * h * h
                visc_dt = 0.0
                ix, iz = ca % self.grid.ncx, ca // self.grid.ncx
                for dz in ti.static(range(-1, 2)):
                    b0, b1 = self.grid.row_range(ix, iz + dz)
                    for b in range(b0, b1):
                        r = xa - self.ps.state.x[b]
                        r2 = r.dot(r)
                        kind_b = self.ps.state.kind[b]
                        fluid_b = kind_b == FLUID
                        if r2 < support2 and r2 > 1e-18 * support2 and (fluid_a or fluid_b):
                            f = kernels.grad_factor(models.kernel, ti.sqrt(r2), h)
                            vab = va - self.ps.state.v[b]
                            dvr = vab.dot(r)
                            drho += m * dvr * f
                            if fluid_a:
                                rho_b = self.ps.state.rho[b]
                                cbar = 0.5 * (c_a + self.ps.c[b])
                                mu = h * dvr / (r2 + eta2)
                                visc_dt = ti.max(visc_dt, ti.abs(mu))
                                pi_ab = 0.0
                                if dvr < 0.0:
                                    a_ab = alpha if fluid_b else alpha * alpha_bound
                                    pi_ab = -a_ab * cbar * mu / (0.5 * (rho_a + rho_b))
                                acc -= m * ((p_a + self.ps.p[b]) / (rho_a * rho_b) + pi_ab) * f * r
                                if ti.static(models.density_diffusion):
                                    if fluid_b:
                                        psi_dot_gradw = -2.0 * (rho_b - rho_a) * r2 * f / (r2 + eta2)
                                        drho += delta * h * cbar * (m / rho_b) * psi_dot_gradw
                if fluid_a:
                    acc[1] -= self.prm.g[None]
                    ti.atomic_max(self.acc_max[None], acc.norm())
                    ti.atomic_min(self.dt_cv_min[None], h / (c_a + visc_dt))
            self.ps.acc[a] = acc
            self.ps.drho[a] = drho

    def time_step(self, cfl: float) -> float:
        """dt = CFL min(sqrt(h / max|F|), min h / (c + visc)) (Monaghan & Kos 1999)."""
        h = self.prm.get("h")
        dt_f = (h / self.acc_max[None]) ** 0.5 if self.acc_max[None] > 0 else float("inf")
        return cfl * min(dt_f, float(self.dt_cv_min[None]))
