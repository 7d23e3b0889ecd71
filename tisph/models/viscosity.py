"""Viscosity between a pair of particles a, b (r = x_a - x_b, v_ab = v_a - v_b, F: grad W_ab = F r).

Monaghan (1992) artificial viscosity ("artificial"), thesis eq. 2.12:
    Pi_ab = -alpha cbar mu_ab / rhobar  if v_ab . r_ab < 0, else 0,
    mu_ab = h v_ab . r_ab / (r_ab^2 + eta^2),  rhobar = (rho_a + rho_b) / 2,
    dv_a/dt += -sum_b m Pi_ab F r.
Lo & Shao (2002) laminar viscosity ("laminar"), thesis eq. 2.13:
    dv_a/dt += sum_b m 4 nu (r_ab . grad W_ab) / ((rho_a + rho_b)(r_ab^2 + eta^2)) v_ab,
with the viscous diffusion limit of the time step dt <= 0.125 h^2 / nu (Morris et al. 1997).

Fluid-wall pairs scale alpha or nu by the boundary's factor (`boundary.wall_factor`).
"""
import math

import taichi as ti

from . import Viscosity


@ti.func
def artificial(alpha, wall_factor, h, cbar, dvr, inv_r2, inv_rho_sum):
    """Pi_ab, with dvr = v_ab . r_ab, inv_r2 = 1 / (r^2 + eta^2), inv_rho_sum = 1 / (rho_a + rho_b).

    Only approaching pairs, without a branch: in a developed flow the sign of v_ab . r_ab is
    a coin toss the CPU mispredicts."""
    mu_approach = h * ti.min(dvr, 0.0) * inv_r2
    return -2.0 * alpha * wall_factor * cbar * mu_approach * inv_rho_sum


@ti.func
def laminar(m, nu, wall_factor, r2, f, inv_r2, inv_rho_sum, dv):
    """The laminar term of a's acceleration (b gets its opposite), dv = v_ab."""
    return 4.0 * m * nu * wall_factor * r2 * f * inv_r2 * inv_rho_sum * dv


def time_step_limit(model: Viscosity, h: float, nu: float) -> float:
    """The viscous diffusion limit on dt (Morris et al. 1997): 0.125 h^2 / nu for the laminar
    model with nu > 0, else none (inf)."""
    if model == Viscosity.LAMINAR and nu > 0:
        return 0.125 * h ** 2 / nu
    return math.inf
