"""Laminar viscosity against start-up plane Poiseuille flow (Morris, Fox & Zhu 1997).

Water at rest between plates at z = 0 and z = d, periodic along x, pushed from t = 0
by a body force F along x:

    v_x(z, t) = F/(2 nu) z (d - z)
                - sum_n 4 F d^2 / (nu pi^3 (2n+1)^3) sin((2n+1) pi z / d) exp(-(2n+1)^2 pi^2 nu t / d^2).

Dynamic boundary particles put the no-slip plane near their first layer, half a
particle outside the plate, so the error is first order in dp: it halves when dp does.
"""
import numpy as np
import pytest

from tisph.config import load_settings

from conftest import SCENES, shared_solver

T_CHECK = 0.1  # s: the first mode has decayed to exp(-pi^2 nu t / d^2) = 37%


def poiseuille(z, t, force, nu, d, terms=60):
    k = 2 * np.arange(terms)[:, None] + 1
    series = 4 * force * d * d / (nu * np.pi ** 3 * k ** 3) * np.sin(k * np.pi * z / d) \
        * np.exp(-(k * np.pi) ** 2 * nu * t / d ** 2)
    return force / (2 * nu) * z * (d - z) - series.sum(axis=0)


def profile_error(dp: float) -> tuple[float, dict]:
    s = load_settings(SCENES / "poiseuille.toml", {"resolution.dp": dp})
    solver = shared_solver(s)
    while solver.t < T_CHECK:
        assert solver.step(), solver.reason
    fluid = solver.fluid_state()
    force, nu, d = s["physics.body_force_x"], s["physics.nu"], s["fluid.depth"]
    exact = poiseuille(fluid["x"][:, 1], solver.t, force, nu, d)
    peak = force * d * d / (8 * nu)
    return np.abs(fluid["v"][:, 0] - exact).max() / peak, fluid


@pytest.mark.slow
def test_start_up_poiseuille_profile_and_its_convergence():
    coarse, _ = profile_error(0.005)  # d / 20
    fine, fluid = profile_error(0.0025)  # d / 40
    assert fine < 0.05  # within 5% of the peak velocity at t = 0.1 s
    assert coarse / fine > 1.6  # first order in dp
    assert np.abs(fluid["v"][:, 1]).max() < 1e-3 * np.abs(fluid["v"][:, 0]).max()  # parallel flow
    x = fluid["x"][:, 0]  # positions stay wrapped into [0, L)
    assert x.min() >= 0.0 and x.max() < 0.06


def test_poiseuille_solution_satisfies_its_own_limits():
    z = np.linspace(0, 0.1, 11)
    np.testing.assert_allclose(poiseuille(z, 0.0, 0.4, 0.01, 0.1), 0.0, atol=2e-5)  # at rest at t = 0
    steady = 0.4 / (2 * 0.01) * z * (0.1 - z)
    np.testing.assert_allclose(poiseuille(z, 50.0, 0.4, 0.01, 0.1), steady, atol=1e-12)
