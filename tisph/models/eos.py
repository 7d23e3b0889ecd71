"""Equations of state P(rho) for weakly compressible SPH.

Tait (Monaghan 1994; Batchelor 1967), thesis eq. 2.6:
    P = B ((rho / rho0)^gamma - 1),  B = c0^2 rho0 / gamma,
    local sound speed c = c0 (rho / rho0)^((gamma - 1) / 2).
Linear (the thesis' eq. 2.7 prints P = c0^2 rho, a typo; see SPEC section 3):
    P = c0^2 (rho - rho0),  c = c0.
"""
import taichi as ti

from . import Eos


@ti.func
def pressure_and_sound(eos: ti.template(), gamma_is_7: ti.template(), rho, rho0, c0, gamma):
    """(P, c) at density rho."""
    return pressure_and_sound_of_ratio(eos, gamma_is_7, rho / rho0, rho0, c0, gamma)


@ti.func
def pressure_and_sound_of_ratio(eos: ti.template(), gamma_is_7: ti.template(), x, rho0, c0, gamma):
    """(P, c) at density rho = x rho0: for gamma = 7 with neither division nor root, so that
    the CPU's listed pair loop can afford it for every partner."""
    p, c = 0.0, c0
    if ti.static(eos == Eos.TAIT):
        b = c0 * c0 * rho0 / gamma
        if ti.static(gamma_is_7):
            x3 = x * x * x
            p = b * (x3 * x3 * x - 1.0)
            c = c0 * x3  # c0 x^((gamma-1)/2)
        else:
            xg = ti.pow(x, gamma)
            p = b * (xg - 1.0)
            c = c0 * ti.sqrt(xg / x)
    else:
        p = c0 * c0 * rho0 * (x - 1.0)
    return p, c


def density_for_pressure(eos: Eos, p, rho0: float, c0: float, gamma: float):
    """Inverse of P(rho) (numpy), for the hydrostatic initial state."""
    if eos == Eos.TAIT:
        b = c0 * c0 * rho0 / gamma
        return rho0 * (1.0 + p / b) ** (1.0 / gamma)
    return rho0 + p / (c0 * c0)
