"""Eddy-viscosity turbulence closures: the sub-particle stress of a fluid particle.

Both models need the velocity gradient (SPEC section 4)

    grad v_a = sum_b (m_b / rho_b) (v_b - v_a) (x) grad W_ab,     S = (grad v + grad v^T) / 2,

over every neighbour (fluid and wall: a wall's velocity is the wall's motion), and
give the stress per unit density T = tau / rho:

- "sps", Dalrymple & Rogers (2006) as in DualSPHysics' Laminar+SPS:
      T_ij = nu_t (2 S_ij - 2/3 S_kk delta_ij) - 2/3 C_I Delta^2 |S|^2 delta_ij,
      nu_t = (C_s Delta)^2 |S|,  |S| = sqrt(2 S_ij S_ij).
  The thesis prints C_I = 0.00066; DualSPHysics' source uses 0.0066 (our default) and
  Delta = sqrt(2 dp^2) / 2 in 2-D, which we follow.
- "mixing_length", the thesis' "RANS" (its eqs. 2.15-2.17): the same stress without
  the C_I term, with mixing length l = C_s h, so nu_t = (C_s h)^2 |S|.

The momentum equation then gains (DualSPHysics' symmetric form of eq. 2.18)

    dv_a/dt += sum_b m_b (T_a / rho_a + T_b / rho_b) . grad W_ab,

with T_b = 0 for wall particles (only the fluid particle's own stress acts there).
The stress lives in one field of 3 numbers per particle (xx, xz, zz), allocated only
when a model is on.
"""

import taichi as ti

from . import Turbulence


def stress_field(real, n: int):
    """The field a model needs: T = tau / rho (xx, xz, zz) per particle."""
    return ti.Vector.field(3, real, n)


def sps_delta(dp: float) -> float:
    """DualSPHysics' 2-D filter width Delta = sqrt(2 dp^2) / 2."""
    return (2.0 * dp * dp) ** 0.5 / 2.0


@ti.func
def gradient_term(weight, dv_ba, r):
    """The pair's share (m_b / rho_b) (v_b - v_a) (x) grad W_ab of grad v_a, given
    weight = (m_b / rho_b) F with grad W_ab = F r."""
    return weight * dv_ba.outer_product(r)


@ti.func
def stress(model: ti.template(), grad, cs, ci, delta, h):
    """T = tau / rho as (xx, xz, zz) from the velocity gradient grad[i, j] = d v_i / d x_j."""
    s_xx, s_zz = grad[0, 0], grad[1, 1]
    s_xz = 0.5 * (grad[0, 1] + grad[1, 0])
    s2 = 2.0 * (s_xx * s_xx + s_zz * s_zz + 2.0 * s_xz * s_xz)  # |S|^2
    length = cs * h
    if ti.static(model == Turbulence.SPS):
        length = cs * delta
    nu_t = length * length * ti.sqrt(s2)
    iso = -2.0 / 3.0 * nu_t * (s_xx + s_zz)
    if ti.static(model == Turbulence.SPS):
        iso -= 2.0 / 3.0 * ci * delta * delta * s2
    return ti.Vector([2.0 * nu_t * s_xx + iso, 2.0 * nu_t * s_xz, 2.0 * nu_t * s_zz + iso])


@ti.func
def momentum(m, f, t_a, t_b, r):
    """The pair's term m (T_a / rho_a + T_b / rho_b) . grad W_ab, given T / rho of both and
    grad W_ab = f r (DualSPHysics' symmetric form of the thesis' eq. 2.18)."""
    return m * f * dot(t_a + t_b, r)


@ti.func
def dot(t, r):
    """The symmetric 2-D tensor (xx, xz, zz) applied to the vector r."""
    return ti.Vector([t[0] * r[0] + t[1] * r[1], t[1] * r[0] + t[2] * r[1]])
