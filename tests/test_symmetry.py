"""A mirror-symmetric start stays mirror-symmetric (and an asymmetric forcing breaks it)."""
import numpy as np

from conftest import shared_solver


L = 0.3


def mirror_partner(x):
    key = {(round(a, 9), round(b, 9)): i for i, (a, b) in enumerate(x)}
    return np.array([key[(round(L - a, 9), round(b, 9))] for a, b in x])


def mirror_error(small_settings, **extra):
    s = small_settings(fluid={"depth": 0.15, "x_min": 0.1, "x_max": 0.2}, **extra)
    solver = shared_solver(s)
    partner = mirror_partner(solver.fluid_state()["x"] - [solver.tank_x(), 0.0])
    while solver.t < 0.1 and solver.step():
        pass
    assert solver.status == "ok"
    f = solver.fluid_state()
    x, v = f["x"] - [solver.tank_x(), 0.0], f["v"]  # tank frame
    err_x = np.abs(x[:, 0] - (L - x[partner, 0])).max() + np.abs(x[:, 1] - x[partner, 1]).max()
    err_v = np.abs(v[:, 0] + v[partner, 0]).max() + np.abs(v[:, 1] - v[partner, 1]).max()
    return err_x, err_v, np.abs(v).max()


def test_collapsing_central_column_stays_symmetric(small_settings):
    err_x, err_v, vmax = mirror_error(small_settings)
    assert vmax > 0.3  # the column really collapses
    assert err_x < 1e-9 and err_v < 1e-7 * vmax


def test_a_moving_tank_breaks_the_symmetry(small_settings):
    err_x, _, _ = mirror_error(small_settings, motion={"type": "sinusoid", "amplitude": 0.01, "period": 0.3})
    assert err_x > 1e-5
