"""Density diffusion between two fluid particles a, b (the delta-SPH term of the continuity equation).

Molteni & Colagrossi (2009) ("molteni"), thesis eq. 2.5:
    drho_a/dt += delta h cbar sum_b (m / rho_b) psi_ab . grad W_ab,
    psi_ab = 2 (rho_b - rho_a) r_ba / (r_ab^2 + eta^2),
so that psi_ab . grad W_ab = -2 (rho_b - rho_a) r^2 F / (r^2 + eta^2).
Fourtakas et al. (2019) ("fourtakas"): the same with rho_b - rho_a less its hydrostatic part
    rho0 ((1 + rho0 g (z_a - z_b) / B)^(1/gamma) - 1)  (Tait, B = c0^2 rho0 / gamma),
    rho0 g (z_a - z_b) / c0^2                          (linear EOS),
which the plain term turns into a spurious flux under gravity.

Walls take no part (DualSPHysics' DDT between fluid particles only).
"""
import taichi as ti

from . import DensityDiffusion, Eos


@ti.func
def hydrostatic_difference(eos: ti.template(), z_ab, rho0, rho0_g, c0, gamma):
    """rho_b - rho_a of still water for z_a - z_b = z_ab (Fourtakas et al. 2019)."""
    result = 0.0
    if ti.static(eos == Eos.TAIT):
        b = c0 * c0 * rho0 / gamma
        result = rho0 * (ti.pow(1.0 + rho0_g * z_ab / b, 1.0 / gamma) - 1.0)
    else:
        result = rho0_g * z_ab / (c0 * c0)
    return result


@ti.func
def fluxes(model: ti.template(), eos: ti.template(), both, rho_a, rho_b, z_ab, delta_h, cbar, m, r2, f, inv_r2,
           rho0, g, c0, gamma):
    """(c_a, c_b) such that a's density rate gains -c_a / rho_b and b's gains -c_b / rho_a, for
    a pair of fluid particles (`both`; 0 otherwise).  delta_h = delta h, z_ab = z_a - z_b."""
    flux_a, flux_b = 0.0, 0.0
    if ti.static(model != DensityDiffusion.NONE):
        if both:
            drho_ba = rho_b - rho_a
            drho_ab = -drho_ba
            if ti.static(model == DensityDiffusion.FOURTAKAS):
                rho0_g = rho0 * g
                drho_ba -= hydrostatic_difference(eos, z_ab, rho0, rho0_g, c0, gamma)
                drho_ab -= hydrostatic_difference(eos, -z_ab, rho0, rho0_g, c0, gamma)
            scale = delta_h * cbar * m * 2.0 * r2 * f * inv_r2
            flux_a, flux_b = scale * drho_ba, scale * drho_ab
    return flux_a, flux_b
