"""Variation 1 at a coarse dp follows linear potential-flow theory at the wave probe.

Measured, t in [0, 2] s, probe 0.05 m from the left wall: RMS difference 7.8% of
the linear peak (0.092 m) and correlation 0.990 at dp = 0.025 m (2.4k
particles); 6.6% and 0.994 at dp = 0.02 m; dp = 0.025 and 0.0125 differ from
each other by 2.6 mm RMS, so what remains is mostly the linear model's own
error: the SPH crest at 1 s is ~10% above it and the trough at 1.9 s ~12% below,
as expected for a standing wave with k eta of 0.1 to 0.16.  Past 2 s the beat
grows the wave beyond 0.1 m and the linear model stops holding.  The tolerance
(RMS < 10% of the peak, correlation > 0.985) fails a wrong sign, a quarter-
period or 0.05 s phase error, a 20% amplitude error or a 10% error in the
natural period (checked below on the linear series itself).
"""
import numpy as np
import pytest

from tisph.config import load_settings
from tisph.analysis.linear_sloshing import LinearSloshing
from tisph.solver import Solver

from conftest import SCENES

pytestmark = pytest.mark.slow  # 2 s of the thesis tank

T_END = 2.0


def score(eta, ref):
    rms = np.sqrt(np.mean((eta - ref) ** 2)) / np.abs(ref).max()
    return rms, np.corrcoef(eta, ref)[0, 1]


def acceptable(eta, ref):
    rms, corr = score(eta, ref)
    return rms < 0.10 and corr > 0.985


@pytest.fixture(scope="module")
def v1_run():
    s = load_settings(SCENES / "sloshing_v1.toml", {"resolution.dp": 0.025, "time.t_end": T_END})
    solver = Solver(s)
    ts, eta = [0.0], [solver.measure()[0]]
    next_t = 0.02
    while solver.t < T_END and solver.advance(next_t):  # to the first step past next_t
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
    assert rms < 0.10 and corr > 0.985, (rms, corr)


def test_the_comparison_rejects_wrong_sign_phase_and_period(v1_run):
    _, ts, _ = v1_run
    linear = LinearSloshing(1.73, 0.6, 0.025, 1.3)
    ref = linear.elevation(0.05, ts)
    assert acceptable(ref, ref)
    assert not acceptable(-ref, ref)
    assert not acceptable(linear.elevation(0.05, ts + 1.3 / 4), ref)
    assert not acceptable(linear.elevation(0.05, ts - 0.05), ref)
    assert not acceptable(1.2 * ref, ref) and not acceptable(0.8 * ref, ref)
    detuned = LinearSloshing(1.73 * 1.1 ** 2, 0.6 * 1.1 ** 2, 0.025, 1.3)  # ~10% longer natural period
    assert not acceptable(detuned.elevation(0.05 * 1.21, ts), ref)
