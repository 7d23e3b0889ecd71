"""Variation 1 at a coarse dp follows linear potential-flow theory at the wave probe.

Measured (dp = 0.025 m, 2.4k particles, t in [0, 2] s, probe 0.05 m from the left
wall): RMS difference 4.5% of the linear peak (0.092 m), correlation 0.997.  By
2.5 s the beat has grown to 0.11-0.14 m, the wave is no longer small and the
linear model stops holding (RMS 12%), so the window ends at 2 s.  The tolerance
(RMS < 8% of peak, correlation > 0.99) is loose enough for round-off and
platform differences, and tight enough that a wrong sign, a quarter-period
phase error or a 10% error in the natural period fails (checked below on the
linear series itself).
"""
import numpy as np
import pytest

from tisph.config import load_settings
from tisph.linear_sloshing import LinearSloshing
from tisph.solver import Solver

from conftest import SCENES

T_END = 2.0


def score(eta, ref):
    rms = np.sqrt(np.mean((eta - ref) ** 2)) / np.abs(ref).max()
    return rms, np.corrcoef(eta, ref)[0, 1]


def acceptable(eta, ref):
    rms, corr = score(eta, ref)
    return rms < 0.08 and corr > 0.99


@pytest.fixture(scope="module")
def v1_run():
    s = load_settings(SCENES / "sloshing_v1.toml", {"resolution.dp": 0.025, "time.t_end": T_END})
    solver = Solver(s)
    ts, eta = [0.0], [solver.measure()[0]]
    next_t = 0.02
    while solver.t < T_END and solver.step():
        if solver.t >= next_t:
            ts.append(solver.t)
            eta.append(solver.measure()[0])
            next_t += 0.02
    assert solver.status == "ok", solver.reason
    return solver, np.array(ts), np.array(eta)


def test_wave_probe_follows_linear_theory(v1_run):
    solver, ts, eta = v1_run
    linear = LinearSloshing(solver.initial.length, solver.initial.still_level, 0.025, 1.3)
    ref = linear.elevation(0.05, ts)
    assert np.abs(ref).max() > 0.05  # a real wave to compare against
    rms, corr = score(eta, ref)
    assert rms < 0.08 and corr > 0.99, (rms, corr)


def test_the_comparison_rejects_wrong_sign_phase_and_period(v1_run):
    _, ts, _ = v1_run
    linear = LinearSloshing(1.73, 0.6, 0.025, 1.3)
    ref = linear.elevation(0.05, ts)
    assert acceptable(ref, ref)
    assert not acceptable(-ref, ref)
    assert not acceptable(linear.elevation(0.05, ts + 1.3 / 4), ref)
    detuned = LinearSloshing(1.73 * 1.1 ** 2, 0.6 * 1.1 ** 2, 0.025, 1.3)  # ~10% longer natural period
    assert not acceptable(detuned.elevation(0.05 * 1.21, ts), ref)
