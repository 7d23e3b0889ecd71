"""The fused, cell-sorted force pass equals a plain O(N^2) NumPy transcription of the equations.

The reference below is written from SPEC section 3 (continuity, momentum with
Monaghan viscosity, Molteni-Colagrossi diffusion between fluid particles,
dynamic boundaries with continuity only), so any optimisation of the hot loop
(reordering, reciprocals, hoisted constants) must reproduce it to round-off.
"""
import numpy as np
import pytest

from tisph.scene import FLUID
from tisph.solver import Solver


def wendland_grad_factor(r, h):
    a = 7.0 / (4.0 * np.pi * h * h)
    q = r / h
    return np.where(q < 2.0, -5.0 * a / h ** 2 * (1.0 - 0.5 * q) ** 3, 0.0)


def reference_rates(x, v, rho, kind, s, mass):
    h, c0, rho0, gamma = s.h, s.c0, s["physics.rho0"], s["physics.gamma"]
    alpha, alpha_b, delta = s["physics.alpha"], s["physics.visco_bound_factor"], s["physics.delta"]
    b_tait = c0 ** 2 * rho0 / gamma
    p = b_tait * ((rho / rho0) ** gamma - 1.0)
    c = c0 * (rho / rho0) ** ((gamma - 1.0) / 2.0)
    eta2 = 0.01 * h * h
    r = x[:, None, :] - x[None, :, :]
    r2 = np.sum(r * r, axis=-1)
    near = (r2 < 4 * h * h) & ~np.eye(len(x), dtype=bool)
    f = np.where(near, wendland_grad_factor(np.sqrt(r2), h), 0.0)
    vab = v[:, None, :] - v[None, :, :]
    dvr = np.sum(vab * r, axis=-1)
    fluid = kind == FLUID
    pair_fluid = fluid[:, None] & fluid[None, :]
    drho = np.sum(mass * dvr * f * (fluid[:, None] | fluid[None, :]), axis=1)
    drho = np.where(fluid, drho, np.sum(mass * dvr * f * fluid[None, :], axis=1))
    cbar = 0.5 * (c[:, None] + c[None, :])
    mu = h * dvr / (r2 + eta2)
    a_ab = np.where(fluid[None, :], alpha, alpha * alpha_b)
    pi = np.where(dvr < 0, -a_ab * cbar * mu / (0.5 * (rho[:, None] + rho[None, :])), 0.0)
    coef = mass * ((p[:, None] + p[None, :]) / (rho[:, None] * rho[None, :]) + pi) * f
    acc = -np.sum(coef[:, :, None] * r, axis=1)
    acc[:, 1] -= s["physics.gravity"]
    psi_dot = -2.0 * (rho[None, :] - rho[:, None]) * r2 * f / (r2 + eta2)
    diffusion = np.sum(delta * h * cbar * (mass / rho[None, :]) * psi_dot * pair_fluid, axis=1)
    drho = drho + np.where(fluid, diffusion, 0.0)
    acc[~fluid] = 0.0
    return acc, drho


@pytest.mark.parametrize("parallel", [False, True])
@pytest.mark.parametrize("extra", [{}, {"physics": {"visco_bound_factor": 0.5, "alpha": 0.1}}])
def test_force_pass_matches_the_plain_transcription(small_settings, extra, parallel):
    s = small_settings(motion={"type": "sinusoid", "amplitude": 0.02, "period": 0.3}, **extra)
    solver = Solver(s, parallel=parallel)  # both the one-thread and the multi-thread compilations
    for _ in range(300):  # a disordered, moving state
        solver.step()
    solver.measure()  # sort and evaluate at the current state
    ps = solver.particles
    d = ps.state.to_numpy()
    order = np.argsort(d["pid"])
    x, v, rho, kind = (d[k][order] for k in ("x", "v", "rho", "kind"))
    assert np.abs(v[kind == FLUID]).max() > 0.01
    acc, drho = ps.acc.to_numpy()[order], ps.drho.to_numpy()[order]
    ref_acc, ref_drho = reference_rates(x, v, rho, kind, s, solver.initial.mass(s["physics.rho0"]))
    np.testing.assert_allclose(acc, ref_acc, rtol=1e-9, atol=1e-9 * np.abs(ref_acc).max())
    np.testing.assert_allclose(drho, ref_drho, rtol=1e-9, atol=1e-9 * np.abs(ref_drho).max())
