"""The numbers the force pass reads at run time, and the pair constants it derives from them.

Numbers live in 0-D fields (`RuntimeParams`), so that a live slider changes them without a
recompile; `pair_constants` reads them once per worker or particle into a vector whose
slots are named by `C`.
"""
import taichi as ti

from ..models import kernels


class C:
    """Slots of the pair-constants vector (`pair_constants`)."""

    (H, M, ETA2, INV_H, A_H2, SUPPORT2, ALPHA, ALPHA_BOUND, NU, DELTA_H, RHO0, INV_RHO0, C0,
     GAMMA) = range(14)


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


@ti.func
def pair_constants(prm: ti.template(), models: ti.template()):
    """The numbers every pair needs, read once per particle: the pair loops store to fields,
    so the compiler would otherwise reload them (and redo the divisions) for every pair.
    A_H2 is alpha_D / h^2, SUPPORT2 (2h)^2, DELTA_H delta h."""
    h, inv_h = prm.h[None], prm.inv_h[None]
    rho0 = prm.rho0[None]
    return ti.Vector([h, prm.m[None], prm.eta2[None], inv_h,
                      kernels.normalisation_from_inv_h(models.kernel, inv_h) * inv_h * inv_h, 4.0 * h * h,
                      prm.alpha[None], prm.alpha_bound[None], prm.nu[None], prm.delta[None] * h,
                      rho0, 1.0 / rho0, prm.c0[None], prm.gamma[None]])
