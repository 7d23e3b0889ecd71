"""Tests for tisph.analysis.linear_sloshing (linear modal sloshing, Faltinsen & Timokha 2009, ch. 5).

Expected values are derived independently here (dispersion relation, quadrature,
RK4 integration of the modal ODE, least-squares harmonic fits, quasi-static
hydrostatics, structural properties of the pressure field), not copied from the
module.
"""
import math

import numpy as np
import pytest

from tisph.analysis.linear_sloshing import (
    G,
    LinearSloshing,
    expansion_coefficients,
    natural_frequencies,
    natural_periods,
)

L, H = 1.73, 0.6  # the thesis tank


def _omega_n(n, length=L, depth=H, g=G):
    k = n * math.pi / length
    return math.sqrt(g * k * math.tanh(k * depth))


def _x_n(n, length=L):
    return -4.0 * length / (n * math.pi) ** 2 if n % 2 else 0.0


def _trapezoid(y, x):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))


# --------------------------------------------------------------------- frequencies
def test_natural_periods_thesis_tank():
    periods = natural_periods(L, H, 3)
    expected = [2 * math.pi / _omega_n(n) for n in (1, 2, 3)]
    np.testing.assert_allclose(periods, expected, rtol=1e-12)
    # rounded figures quoted in the thesis
    assert abs(periods[0] - 1.67) < 0.01
    assert abs(periods[2] - 0.86) < 0.01
    np.testing.assert_allclose(natural_frequencies(L, H, 3), [_omega_n(n) for n in (1, 2, 3)], rtol=1e-12)


def test_natural_frequencies_limits():
    # shallow water: omega_1 -> pi sqrt(g h) / L ; deep water: omega_n -> sqrt(g k_n)
    w_shallow = natural_frequencies(10.0, 1e-3, 1)[0]
    assert w_shallow == pytest.approx(math.pi * math.sqrt(G * 1e-3) / 10.0, rel=1e-6)
    w_deep = natural_frequencies(1.0, 50.0, 4)
    k = np.arange(1, 5) * math.pi
    np.testing.assert_allclose(w_deep, np.sqrt(G * k), rtol=1e-12)


# --------------------------------------------------------------------- modal structure
def test_expansion_coefficients_match_quadrature():
    x = np.linspace(0.0, L, 20001)
    xn = expansion_coefficients(L, 9)
    for n in range(1, 10):
        quad = 2.0 / L * _trapezoid((x - L / 2) * np.cos(n * math.pi * x / L), x)
        assert xn[n - 1] == pytest.approx(quad, abs=1e-8)
        assert xn[n - 1] == pytest.approx(_x_n(n), abs=1e-14)
    assert np.all(xn[1::2] == 0.0)


def test_even_modes_have_exactly_zero_response():
    m = LinearSloshing(L, H, 0.02, 1.3, n_modes=20)
    t = np.linspace(0.0, 20.0, 401)
    beta = m.modal_amplitudes(t)
    assert beta.shape == (20, t.size)
    assert np.all(beta[1::2] == 0.0)
    assert np.all(m.steady_amplitudes()[1::2] == 0.0)
    assert np.any(beta[0::2] != 0.0)
    # only odd (antisymmetric about the centre) modes => eta(L - x) = -eta(x)
    for x in (0.0, 0.3, 0.7):
        np.testing.assert_allclose(m.elevation(L - x, t), -m.elevation(x, t), atol=1e-12)


# --------------------------------------------------------------------- start from rest
def test_starts_from_rest():
    m = LinearSloshing(L, H, 0.01, 1.5)
    dt = 1e-6
    for x in (0.0, 0.4, L):
        assert m.elevation(x, 0.0) == 0.0
        # forward difference: d eta/dt(0) = 0 => eta(dt) = O(dt^2)
        assert abs(m.elevation(x, dt) - m.elevation(x, 0.0)) / dt < 1e-5
    np.testing.assert_array_equal(m.modal_amplitudes(0.0), 0.0)
    np.testing.assert_allclose(m.modal_velocities(0.0), 0.0, atol=1e-15)


def test_modal_ode_residual_finite_difference():
    a_amp, period = 0.01, 1.5
    m = LinearSloshing(L, H, a_amp, period, n_modes=7)
    w = 2 * math.pi / period
    dt = 1e-4
    t = np.linspace(0.1, 5.0, 50)
    b0, bp, bm = m.modal_amplitudes(t), m.modal_amplitudes(t + dt), m.modal_amplitudes(t - dt)
    acc = -a_amp * w**2 * np.cos(w * t)
    for n in (1, 3, 5, 7):
        i = n - 1
        wn = _omega_n(n)
        bdd = (bp[i] - 2 * b0[i] + bm[i]) / dt**2
        residual = bdd + wn**2 * b0[i] + wn**2 / G * _x_n(n) * acc
        scale = wn**2 * np.max(np.abs(b0[i])) + wn**2 / G * abs(_x_n(n)) * a_amp * w**2
        assert np.max(np.abs(residual)) < 1e-4 * scale
        # modal velocity is the time derivative
        vel = (bp[i] - bm[i]) / (2 * dt)
        np.testing.assert_allclose(m.modal_velocities(t)[i], vel, atol=1e-6 * scale / wn)


def _rk4_mode(n, a_amp, period, t_end, dt):
    """Integrate beta'' + wn^2 beta = -(wn^2/g) X_n a(t) from rest (independent RK4)."""
    wn, xn, w = _omega_n(n), _x_n(n), 2 * math.pi / period

    def rhs(t, y):
        acc = -a_amp * w**2 * math.cos(w * t)
        return np.array([y[1], -(wn**2) * y[0] - wn**2 / G * xn * acc])

    steps = int(round(t_end / dt))
    y, ts, ys = np.zeros(2), [0.0], [0.0]
    for i in range(steps):
        t = i * dt
        k1 = rhs(t, y)
        k2 = rhs(t + dt / 2, y + dt / 2 * k1)
        k3 = rhs(t + dt / 2, y + dt / 2 * k2)
        k4 = rhs(t + dt, y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        ts.append((i + 1) * dt)
        ys.append(y[0])
    return np.array(ts), np.array(ys)


@pytest.mark.parametrize("n,period", [(1, 1.5), (3, 1.5), (1, 2 * math.pi / _omega_n(1))])
def test_modal_amplitudes_match_rk4(n, period):
    a_amp = 0.01
    m = LinearSloshing(L, H, a_amp, period, n_modes=3)
    ts, ys = _rk4_mode(n, a_amp, period, t_end=6.0, dt=2e-3)
    beta = m.modal_amplitudes(ts)[n - 1]
    assert np.max(np.abs(beta - ys)) < 1e-6 * np.max(np.abs(ys))


# --------------------------------------------------------------------- steady response
def test_steady_amplitude_from_harmonic_fit():
    a_amp, period = 0.01, 1.4
    m = LinearSloshing(L, H, a_amp, period, n_modes=5)
    w = 2 * math.pi / period
    t = np.linspace(0.0, 60.0, 6001)
    beta = m.modal_amplitudes(t)
    steady = m.steady_amplitudes()
    for n in (1, 3, 5):
        wn = _omega_n(n)
        basis = np.stack([np.cos(w * t), np.sin(w * t), np.cos(wn * t), np.sin(wn * t)], axis=1)
        coef, *_ = np.linalg.lstsq(basis, beta[n - 1], rcond=None)
        closed = (wn**2 * _x_n(n) * a_amp * w**2 / G) / (wn**2 - w**2)
        assert coef[0] == pytest.approx(closed, rel=1e-8)
        assert steady[n - 1] == pytest.approx(closed, rel=1e-12)
        # from rest, the free oscillation cancels the steady part at t = 0
        assert coef[2] == pytest.approx(-closed, rel=1e-8)
        assert abs(coef[1]) < 1e-10 * abs(closed) and abs(coef[3]) < 1e-10 * abs(closed)
    # period 1.4 s < T1: above the first resonance the steady response is in
    # antiphase with the quasi-static tilt (surface falls at x = L at t = 0) ...
    k = np.arange(1, 6) * math.pi / L
    assert np.sum(steady * np.cos(k * L)) < 0
    # ... whereas below resonance the fluid piles up at the wall opposite to the
    # acceleration: at t = 0 the tank accelerates towards -x, so it rises at x = L
    slow = LinearSloshing(L, H, a_amp, 3.0, n_modes=5)
    assert np.sum(slow.steady_amplitudes() * np.cos(k * L)) > 0


def test_quasi_static_limit():
    a_amp, period = 0.05, 500.0
    m = LinearSloshing(L, H, a_amp, period)
    w = 2 * math.pi / period
    k = np.arange(1, m.n_modes + 1) * math.pi / L
    x = np.linspace(0.0, L, 41)
    for t in (0.0, 0.3 * period, 0.8 * period):
        acc = -a_amp * w**2 * math.cos(w * t)
        steady_eta = np.cos(k[:, None] * x[None, :]).T @ m.steady_amplitudes() * math.cos(w * t)
        quasi = -(acc / G) * (x - L / 2)
        scale = a_amp * w**2 / G * L / 2
        # truncation of the 1/n^2 cosine series for x - L/2 (bounded at the walls)
        assert np.max(np.abs(steady_eta - quasi)) < 0.01 * scale
    # the total response from rest = steady part + an undamped free oscillation of the
    # same size: bounded by twice the quasi-static tilt
    tt = np.linspace(0.0, 50.0, 501)
    assert np.max(np.abs(m.elevation(L, tt))) < 2.01 * a_amp * w**2 / G * L / 2


# --------------------------------------------------------------------- resonance
def test_resonance_linear_growth():
    a_amp = 0.005
    w1 = _omega_n(1)
    m = LinearSloshing(L, H, a_amp, 2 * math.pi / w1, n_modes=9)
    t = np.linspace(0.0, 40.0, 8001)
    beta = m.modal_amplitudes(t)
    assert np.all(np.isfinite(beta))
    f1 = w1**2 * _x_n(1) * a_amp * w1**2 / G
    np.testing.assert_allclose(beta[0], f1 * t * np.sin(w1 * t) / (2 * w1), atol=1e-12, rtol=1e-9)
    # envelope grows linearly: |t sin(w1 t)| peaks near the last quarter-period of
    # each period, t = (j + 3/4) T1, so the ratio of peaks is 11.75 / 2.75
    t1 = 2 * math.pi / w1
    early = np.max(np.abs(beta[0][(t > 2 * t1) & (t < 3 * t1)]))
    late = np.max(np.abs(beta[0][(t > 11 * t1) & (t < 12 * t1)]))
    assert late / early == pytest.approx(11.75 / 2.75, rel=0.01)
    assert late == pytest.approx(abs(f1) * 11.75 * t1 / (2 * w1), rel=0.01)
    assert np.isinf(m.steady_amplitudes()[0])
    assert np.all(np.isfinite(m.steady_amplitudes()[1:]))
    assert np.all(np.isfinite(m.elevation(0.0, t)))
    # continuity: a period detuned by 1e-12 changes beta_1 physically by ~ t d(omega)
    # ~ 1e-10 relative; the naive (cos wt - cos w1 t)/(w1^2 - w^2) would lose ~1e-3
    # relative to cancellation here.
    near = LinearSloshing(L, H, a_amp, 2 * math.pi / w1 * (1 + 1e-12), n_modes=9)
    np.testing.assert_allclose(near.modal_amplitudes(t)[0], beta[0], atol=1e-8 * np.max(np.abs(beta[0])))


# --------------------------------------------------------------------- pressure
def test_pressure_at_still_level_equals_weight_of_elevation():
    rho, a_amp, period = 1000.0, 0.01, 1.5
    m = LinearSloshing(L, H, a_amp, period)
    w = 2 * math.pi / period
    t = np.linspace(0.0, 10.0, 201)
    # p(h) - rho g eta = rho a [ sum_{n<=N} X_n cos(k_n x) - (x - L/2) ]; the tail of the
    # odd 1/n^2 series beyond N is bounded by (4L/pi^2) (1/(2N)).
    tol = rho * a_amp * w**2 * 4 * L / math.pi**2 / (2 * m.n_modes)
    worst = 0.0
    for x in (0.0, 0.25, L / 2, 1.2, L):
        diff = np.abs(m.pressure(x, H, t, rho) - rho * G * m.elevation(x, t))
        worst = max(worst, np.max(diff))
    assert worst < tol
    assert tol < 0.01 * rho * G * np.max(np.abs(m.elevation(L, t)))  # i.e. a meaningful check


def test_pressure_hydrostatic_without_motion():
    m = LinearSloshing(L, H, 0.0, 1.5, n_modes=15)
    t = np.linspace(0.0, 5.0, 11)
    for x in (0.0, 0.5, L):
        for z in (0.0, 0.2, H):
            np.testing.assert_allclose(m.pressure(x, z, t, 1000.0), 1000.0 * G * (H - z), atol=1e-9)


def test_pressure_wall_and_bottom_conditions_and_laplace():
    # Linear Euler in the tank frame: rho u_t = -p_x - rho a, rho w_t = -p_z - rho g.
    # At the walls u = 0 => p_x = -rho a; at the bottom w = 0 => p_z = -rho g.
    # p - rho g (h - z) is harmonic in (x, z).
    rho, a_amp, period = 1000.0, 0.02, 1.2
    m = LinearSloshing(L, H, a_amp, period, n_modes=30)
    w = 2 * math.pi / period
    t = np.array([0.7, 2.3, 4.1])
    acc = -a_amp * w**2 * np.cos(w * t)
    d = 1e-5
    for z in (0.1, 0.35, 0.55):
        px0 = (m.pressure(d, z, t, rho) - m.pressure(0.0, z, t, rho)) / d
        pxl = (m.pressure(L, z, t, rho) - m.pressure(L - d, z, t, rho)) / d
        np.testing.assert_allclose(px0, -rho * acc, rtol=2e-3)
        np.testing.assert_allclose(pxl, -rho * acc, rtol=2e-3)
    for x in (0.1, 0.9, 1.5):
        pz = (m.pressure(x, d, t, rho) - m.pressure(x, 0.0, t, rho)) / d
        np.testing.assert_allclose(pz, -rho * G, rtol=1e-4)
    dd = 1e-3
    for x, z in ((0.5, 0.3), (1.1, 0.45)):
        def q(xx, zz):
            return m.pressure(xx, zz, t, rho) - rho * G * (H - zz)

        lap = (q(x + dd, z) + q(x - dd, z) + q(x, z + dd) + q(x, z - dd) - 4 * q(x, z)) / dd**2
        pxx = np.abs(q(x + dd, z) - 2 * q(x, z) + q(x - dd, z)) / dd**2
        assert np.all(np.abs(lap) < 1e-3 * np.maximum(pxx, 1.0))


def test_pressure_rejects_points_above_still_level():
    m = LinearSloshing(L, H, 0.01, 1.5)
    with pytest.raises(ValueError, match="z"):
        m.pressure(0.0, H + 0.01, 1.0)


# --------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "kwargs,name",
    [
        (dict(length=0.0), "length"),
        (dict(length=-1.0), "length"),
        (dict(depth=0.0), "depth"),
        (dict(period=-2.0), "period"),
        (dict(period=0.0), "period"),
        (dict(n_modes=0), "n_modes"),
        (dict(n_modes=2.5), "n_modes"),
        (dict(amplitude=-0.01), "amplitude"),
        (dict(amplitude=float("nan")), "amplitude"),
    ],
)
def test_validation(kwargs, name):
    args = dict(length=L, depth=H, amplitude=0.01, period=1.5)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        LinearSloshing(**args)


def test_function_validation():
    with pytest.raises(ValueError, match="length"):
        natural_frequencies(-1.0, H, 3)
    with pytest.raises(ValueError, match="depth"):
        natural_periods(L, 0.0, 3)
    with pytest.raises(ValueError, match="n_modes"):
        natural_frequencies(L, H, 0)
