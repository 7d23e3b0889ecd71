"""Verlet and Symplectic agree on a short sloshing run; Euler steps alone are flagged unstable.

Measured (0.3 m tank, 0.2 m of water, dp = 0.01, A = 0.01 m, T = 0.5 s, 0.6 s, 6.5k steps):
wave probe RMS difference 1.4e-6 m against a 0.037 m response (4e-5), wall pressure 0.3%
(its acoustic noise). Every step an Euler step (verlet_steps = 1) is first order and
blows up: densities leave [700, 1300] at t = 0.35 s.
"""
import numpy as np
import pytest

from conftest import shared_solver


PROBES = [{"name": "eta", "type": "elevation", "x": 0.02}, {"name": "p", "type": "pressure", "x": 0.01, "z": 0.05}]
MOTION = {"type": "sinusoid", "amplitude": 0.01, "period": 0.5}


def series(small_settings, t_end, **time):
    solver = shared_solver(small_settings(motion=MOTION, time=time, probes=PROBES))
    rows, next_t = [], 0.0
    while solver.t < t_end:
        if solver.t >= next_t:
            rows.append(solver.measure())
            next_t += 0.01
        if not solver.step():
            break
    return solver, np.array(rows)


@pytest.mark.slow
def test_verlet_agrees_with_symplectic(small_settings):
    sym_solver, sym = series(small_settings, 0.6, integrator="symplectic")
    ver_solver, ver = series(small_settings, 0.6, integrator="verlet")
    assert sym_solver.status == ver_solver.status == "ok"
    n = min(len(sym), len(ver))
    eta_amp = np.abs(sym[:n, 0]).max()
    assert eta_amp > 0.02
    assert np.sqrt(np.mean((sym[:n, 0] - ver[:n, 0]) ** 2)) < 1e-3 * eta_amp
    p_amp = np.abs(sym[:n, 1] - sym[0, 1]).max()
    assert np.sqrt(np.mean((sym[:n, 1] - ver[:n, 1]) ** 2)) < 0.02 * p_amp
    assert not np.array_equal(sym[:n], ver[:n])  # two different schemes really ran


def test_euler_steps_alone_are_flagged_unstable(small_settings):
    solver, _ = series(small_settings, 0.6, integrator="verlet", verlet_steps=1)
    assert solver.status == "unstable"
    assert "density outside" in solver.reason and solver.t < 0.6
