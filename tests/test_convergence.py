"""Self-convergence: the ladder's figures on known sequences, and a cheap ladder of real runs
whose wave error falls as dp falls (issue 21's ladder, at test size)."""
import numpy as np
import pytest

from tisph.analysis import convergence as cv


def test_richardson_order_recovers_the_order_of_a_known_sequence():
    dps = (0.02, 0.014, 0.01)  # the ladder's ratios, not constant
    for p in (1.0, 1.5, 2.0, 3.0):
        u = {d: 0.3 + 0.7 * d ** p for d in dps}
        assert cv.richardson_order(dps, abs(u[0.02] - u[0.014]), abs(u[0.014] - u[0.01])) == pytest.approx(p, abs=1e-9)
    assert np.isnan(cv.richardson_order(dps, 1.0, 2.0))  # differences growing with refinement: no order
    assert np.isnan(cv.richardson_order((0.01, 0.014, 0.02), 1.0, 0.5))  # not coarse to fine


def test_fitted_order_ordering_and_the_converged_resolution():
    dps = np.array([0.02, 0.014, 0.01, 0.008])
    errors = 5.0 * dps ** 2
    assert cv.fitted_order(dps, errors) == pytest.approx(2.0, abs=1e-12)
    assert cv.is_ordered(dps, errors) and not cv.is_ordered(dps, errors[[0, 2, 1, 3]])
    assert cv.converged_from(dps, errors, 5.0 * 0.014 ** 2) == 0.014
    assert cv.converged_from(dps, errors, 5.0 * 0.014 ** 2 * 0.99) == 0.01
    assert np.isnan(cv.converged_from(dps, errors, 1e-9))


def test_difference_rms_interpolates_onto_the_reference_times():
    t_ref = np.arange(0.0, 1.0001, 0.01)
    t = t_ref[:-1] + 0.004  # rows a fraction of a step later, as a coarser run's are
    y = 2.0 * t + 1.0
    assert cv.difference_rms(t, y, t_ref, 2.0 * t_ref + 1.0, (0.0, 1.0)) == pytest.approx(0.0, abs=1e-12)
    assert cv.difference_rms(t, y + 0.3, t_ref, 2.0 * t_ref + 1.0, (0.2, 0.5)) == pytest.approx(0.3)


@pytest.mark.slow
def test_wave_error_falls_as_dp_falls_in_a_shaken_tank(small_settings):
    """The small tank shaken near its first mode, 0.4 s, dp 0.02 to 0.01 against dp 0.007."""
    probes = [{"name": "eta", "type": "elevation", "x": 0.02}]
    dps = [0.02, 0.014, 0.01, 0.007]
    runs = {}
    from tisph.solver import Solver

    for dp in dps:
        solver = Solver(small_settings(resolution={"dp": dp}, probes=probes,
                                       motion={"type": "sinusoid", "amplitude": 0.005, "period": 0.5}))
        rows, due = [], 0.0
        while solver.t < 0.4:
            assert solver.advance(due)
            if solver.t >= due - 1e-12:
                rows.append((solver.t, solver.measure()[0]))
                due += 0.01
        runs[dp] = np.array(rows)
    t_ref, eta_ref = runs[0.007].T
    assert np.abs(eta_ref).max() > 0.005  # it sloshes: 5 mm and more at the probe
    errors = [cv.difference_rms(*runs[dp].T, t_ref, eta_ref, (0.0, 0.4)) for dp in dps[:-1]]
    assert cv.is_ordered(dps[:-1], errors), errors
    assert cv.fitted_order(dps[:-1], errors) > 1.0, errors
