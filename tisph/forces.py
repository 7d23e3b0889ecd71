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

from dataclasses import dataclass

import taichi as ti

from . import eos, kernels, turbulence
from .config import Settings
from .particles import EXCLUDED
from .scene import FLUID


ARTIFICIAL, LAMINAR = 0, 1
VISCOSITY = {"artificial": ARTIFICIAL, "laminar": LAMINAR}
NO_DIFFUSION, MOLTENI, FOURTAKAS = 0, 1, 2
DIFFUSION = {"none": NO_DIFFUSION, "molteni": MOLTENI, "fourtakas": FOURTAKAS}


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
        self.real = real
        self.acc_max = ti.field(real, ())
        self.dt_cv_min = ti.field(real, ())
        self.tau = None  # T = tau / rho (xx, xz, zz) per particle, allocated with a turbulence model

    def allocate_for(self, models: Models) -> None:
        """Allocate what `models` needs beyond the base fields (once; never freed)."""
        if models.turbulence != turbulence.NO_TURBULENCE and self.tau is None:
            self.tau = ti.Vector.field(3, self.real, self.ps.n)

    def bytes(self) -> int:
        """Memory of the model fields in use (the turbulence stress)."""
        from .particles import field_bytes

        return field_bytes(self.tau) if self.tau is not None else 0

    @ti.kernel
    def evaluate(self, models: ti.template()):
        ps, prm = self.ps, self.prm
        rho0, c0, gamma = prm.rho0[None], prm.c0[None], prm.gamma[None]
        self.acc_max[None] = 0.0
        self.dt_cv_min[None] = 1e30
        ti.loop_config(serialize=self.serial)
        for i in range(ps.n):  # once per particle: P, c and 1/rho
            rho = ps.state.rho[i]
            ps.p[i], ps.c[i] = eos.pressure_and_sound(models.eos, models.gamma_is_7, rho, rho0, c0, gamma)
            ps.inv_rho[i] = 1.0 / rho
        if ti.static(models.turbulence != turbulence.NO_TURBULENCE):
            ti.loop_config(serialize=self.serial)
            for a in range(ps.n):
                tau = ti.Vector([0.0, 0.0, 0.0])
                if ps.cell[a] != self.grid.out and ps.state.kind[a] == FLUID:
                    tau = self._stress(models, a, ps.cell[a])
                self.tau[a] = tau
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
    def _boundary_sum(self, models: ti.template(), a, ca):
        """DBC: a boundary particle's density rate, from its fluid neighbours only."""
        x, v, kind = ti.static(self.ps.state.x, self.ps.state.v, self.ps.state.kind)
        h, m = self.prm.h[None], self.prm.m[None]
        inv_h = 1.0 / h
        a_h2 = kernels.normalisation(models.kernel, h) * inv_h * inv_h
        support2 = 4.0 * h * h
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
        h, m = prm.h[None], prm.m[None]
        inv_h = 1.0 / h
        a_h2 = kernels.normalisation(models.kernel, h) * inv_h * inv_h
        support2 = 4.0 * h * h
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
        """A fluid particle's acceleration and density rate: every term of the module docstring.

        The self-pair (r = 0) adds exactly zero to every sum, so it needs no test.
        """
        x, v, rho, kind = ti.static(self.ps.state.x, self.ps.state.v, self.ps.state.rho, self.ps.state.kind)
        p, c, inv_rho = ti.static(self.ps.p, self.ps.c, self.ps.inv_rho)
        prm = self.prm
        h, m, eta2 = prm.h[None], prm.m[None], prm.eta2[None]
        alpha, alpha_bound, nu, delta_h = prm.alpha[None], prm.alpha_bound[None], prm.nu[None], prm.delta[None] * h
        rho0_g, c0, gamma = prm.rho0[None] * prm.g[None], prm.c0[None], prm.gamma[None]
        inv_h = 1.0 / h
        a_h2 = kernels.normalisation(models.kernel, h) * inv_h * inv_h
        support2 = 4.0 * h * h
        xa, va, rho_a, p_a, c_a = x[a], v[a], rho[a], p[a], c[a]
        m_inv_rho_a = m * inv_rho[a]
        acc = ti.Vector([0.0, 0.0])
        tau_a = ti.Vector([0.0, 0.0, 0.0])
        if ti.static(models.turbulence != turbulence.NO_TURBULENCE):
            tau_a = self.tau[a] * inv_rho[a]
        drho, visc_dt = 0.0, 0.0
        ix, iz = ca % self.grid.ncx, ca // self.grid.ncx
        for dz, k in ti.static(ti.ndrange((-1, 2), self.grid.segments)):
            b0, b1, shift = self.grid.row_segment(ix, iz + dz, k)
            for b in range(b0, b1):
                r = self.grid.separation(xa, x[b], shift)
                r2 = r.dot(r)
                if r2 < support2:
                    f = kernels.grad_factor_q(models.kernel, ti.sqrt(r2) * inv_h, a_h2)
                    dvr = (va - v[b]).dot(r)
                    inv_r2 = 1.0 / (r2 + eta2)
                    mu = h * dvr * inv_r2
                    visc_dt = ti.max(visc_dt, ti.abs(mu))
                    drho += m * dvr * f
                    cbar = 0.5 * (c_a + c[b])
                    fluid_b = kind[b] == FLUID
                    wall_factor = 1.0 if fluid_b else alpha_bound
                    pi_ab = 0.0
                    if ti.static(models.viscosity == ARTIFICIAL):
                        if dvr < 0.0:
                            pi_ab = -2.0 * alpha * wall_factor * cbar * mu / (rho_a + rho[b])
                    else:
                        acc += 4.0 * m * nu * wall_factor * r2 * f * inv_r2 / (rho_a + rho[b]) * (va - v[b])
                    acc -= (m_inv_rho_a * (p_a + p[b]) * inv_rho[b] + m * pi_ab) * f * r
                    if ti.static(models.turbulence != turbulence.NO_TURBULENCE):
                        tau_ab = tau_a
                        if fluid_b:
                            tau_ab += self.tau[b] * inv_rho[b]
                        acc += m * f * turbulence.dot(tau_ab, r)
                    if ti.static(models.density_diffusion != NO_DIFFUSION):
                        if fluid_b:  # psi_ab . grad W_ab = -2 (rho_b - rho_a) r^2 F / (r^2 + eta^2)
                            drho_ba = rho[b] - rho_a
                            if ti.static(models.density_diffusion == FOURTAKAS):
                                drho_ba -= self._hydrostatic_difference(models, r[1], rho0_g, c0, gamma)
                            drho -= delta_h * cbar * m * inv_rho[b] * 2.0 * drho_ba * r2 * f * inv_r2
        acc += ti.Vector([prm.g_x[None], -prm.g[None]])
        ti.atomic_max(self.acc_max[None], acc.norm())
        ti.atomic_min(self.dt_cv_min[None], h / (c_a + visc_dt))
        return acc, drho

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
        dt_f = (h / self.acc_max[None]) ** 0.5 if self.acc_max[None] > 0 else float("inf")
        return cfl * min(dt_f, float(self.dt_cv_min[None]))
