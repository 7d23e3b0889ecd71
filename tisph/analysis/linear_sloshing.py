"""Linear potential-flow sloshing in a 2-D rectangular tank under horizontal forcing.

Reference: O. M. Faltinsen & A. N. Timokha, *Sloshing*, Cambridge University
Press, 2009, ch. 5 (linear modal theory).

Conventions (matching :class:`tisph.motion.Sinusoid`):

* tank length ``L``, still depth ``h``; tank-frame ``x`` in ``[0, L]`` from the
  left wall, ``z`` upward from the tank bottom (still surface at ``z = h``);
* tank displacement ``S(t) = A cos(omega t)``, so the tank starts at rest at
  ``S(0) = A`` with the fluid at rest and the surface flat; tank acceleration
  ``a(t) = S''(t) = -A omega^2 cos(omega t)``;
* surface elevation ``eta(x, t) = sum_n beta_n(t) cos(k_n x)``, ``k_n = n pi / L``.

Derivation (tank frame, relative potential ``phi = sum_n R_n(t) cos(k_n x)
cosh(k_n z)/cosh(k_n h)``, so ``phi_x = 0`` on the walls and ``phi_z = 0`` on the
bottom).  The linearised Bernoulli equation in the accelerating frame is
``p/rho + phi_t + g z + a (x - L/2) = const``; at ``z = h`` (``p = 0``) and with
``x - L/2 = sum_n X_n cos(k_n x)`` it gives ``R_n' = -(g beta_n + a X_n)``.  The
kinematic condition gives ``beta_n' = k_n tanh(k_n h) R_n``.  Hence the modal
system of Faltinsen & Timokha (2009, ch. 5)::

    beta_n'' + omega_n^2 beta_n = -(omega_n^2 / g) X_n a(t),
    omega_n^2 = g k_n tanh(k_n h).

Only odd modes are forced (``X_n = 0`` for even ``n``).  No damping is included,
so the free oscillations excited by the start from rest never decay.
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

G = 9.81

__all__ = [
    "G",
    "natural_frequencies",
    "natural_periods",
    "expansion_coefficients",
    "LinearSloshing",
]


def _check_positive(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} must be positive and finite, got {value!r}")
    return v


def _check_n_modes(value) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"n_modes must be a positive integer, got {value!r}")
    if value < 1:
        raise ValueError(f"n_modes must be a positive integer, got {value!r}")
    return int(value)


def _wavenumbers(length: float, n_modes: int) -> np.ndarray:
    return np.arange(1, n_modes + 1) * (math.pi / length)


def natural_frequencies(length, depth, n_modes, g=G) -> np.ndarray:
    """Natural angular frequencies omega_n, n = 1..n_modes [rad/s].

    Dispersion relation omega_n^2 = g k_n tanh(k_n h), k_n = n pi / L
    (Faltinsen & Timokha 2009, ch. 4-5).
    """
    length = _check_positive("length", length)
    depth = _check_positive("depth", depth)
    n_modes = _check_n_modes(n_modes)
    g = _check_positive("g", g)
    k = _wavenumbers(length, n_modes)
    return np.sqrt(g * k * np.tanh(k * depth))


def natural_periods(length, depth, n_modes, g=G) -> np.ndarray:
    """Natural periods T_n = 2 pi / omega_n, n = 1..n_modes [s] (Faltinsen & Timokha 2009)."""
    return 2.0 * math.pi / natural_frequencies(length, depth, n_modes, g)


def expansion_coefficients(length, n_modes) -> np.ndarray:
    """Coefficients X_n of x - L/2 = sum_{n>=1} X_n cos(n pi x / L) on [0, L].

    X_n = (2/L) int_0^L (x - L/2) cos(k_n x) dx = 2 L ((-1)^n - 1) / (n pi)^2:
    -4 L / (n pi)^2 for odd n, exactly 0 for even n (Faltinsen & Timokha 2009, ch. 5).
    """
    length = _check_positive("length", length)
    n_modes = _check_n_modes(n_modes)
    n = np.arange(1, n_modes + 1)
    return np.where(n % 2 == 1, -4.0 * length / (n * math.pi) ** 2, 0.0)


def _cosh_ratio(k: np.ndarray, z: np.ndarray, h: float) -> np.ndarray:
    """cosh(k z) / cosh(k h) for 0 <= z <= h, without overflow for large k h."""
    return np.exp(k * (z - h)) * (1.0 + np.exp(-2.0 * k * z)) / (1.0 + np.exp(-2.0 * k * h))


@dataclass(frozen=True)
class LinearSloshing:
    """Linear modal sloshing solution for S(t) = A cos(2 pi t / period), from rest.

    Faltinsen & Timokha 2009, ch. 5.  ``n_modes`` cosine modes are kept; the
    series for the elevation converges like 1/n^2.
    """

    length: float
    depth: float
    amplitude: float
    period: float
    n_modes: int = 99
    g: float = G

    def __post_init__(self):
        _check_positive("length", self.length)
        _check_positive("depth", self.depth)
        _check_positive("period", self.period)
        _check_n_modes(self.n_modes)
        _check_positive("g", self.g)
        a = self.amplitude
        if isinstance(a, bool) or not isinstance(a, numbers.Real) or not math.isfinite(float(a)):
            raise ValueError(f"amplitude must be a finite real number, got {a!r}")
        if a < 0:
            raise ValueError(f"amplitude must be non-negative, got {a!r}")

    # -- derived quantities -------------------------------------------------
    @property
    def omega(self) -> float:
        """Forcing angular frequency 2 pi / period."""
        return 2.0 * math.pi / self.period

    @property
    def wavenumbers(self) -> np.ndarray:
        """k_n = n pi / L, n = 1..n_modes."""
        return _wavenumbers(float(self.length), self.n_modes)

    @property
    def natural_frequencies(self) -> np.ndarray:
        """omega_n, n = 1..n_modes."""
        return natural_frequencies(self.length, self.depth, self.n_modes, self.g)

    @property
    def expansion_coefficients(self) -> np.ndarray:
        """X_n of x - L/2 in cos(k_n x)."""
        return expansion_coefficients(self.length, self.n_modes)

    def forcing(self) -> np.ndarray:
        """F_n = omega_n^2 X_n A omega^2 / g: beta_n'' + omega_n^2 beta_n = F_n cos(omega t)."""
        wn = self.natural_frequencies
        return wn**2 * self.expansion_coefficients * self.amplitude * self.omega**2 / self.g

    def acceleration(self, t) -> np.ndarray:
        """Tank acceleration a(t) = S''(t) = -A omega^2 cos(omega t)."""
        t = np.asarray(t, dtype=float)
        return -self.amplitude * self.omega**2 * np.cos(self.omega * t)

    # -- solution -------------------------------------------------------------
    def modal_amplitudes(self, t) -> np.ndarray:
        """beta_n(t), shape (n_modes,) + shape(t), for the start from rest.

        beta_n = F_n (cos(omega t) - cos(omega_n t)) / (omega_n^2 - omega^2)
        (Faltinsen & Timokha 2009, ch. 5), evaluated in the equivalent form
        F_n t sin(s t / 2)/s * sinc(d t / 2), s = omega_n + omega, d = omega_n - omega,
        which is free of cancellation near resonance and reduces exactly to the
        resonant limit F_n t sin(omega t) / (2 omega) when omega == omega_n.
        """
        t, f, s, d = self._modal_terms(t)
        # sin(d t/2)/(d t/2) == np.sinc(d t / (2 pi))
        return f * t * np.sin(0.5 * s * t) / s * np.sinc(d * t / (2.0 * math.pi))

    def _modal_terms(self, t):
        """t as an array, and F_n, omega_n + omega, omega_n - omega shaped to broadcast against it."""
        t = np.asarray(t, dtype=float)
        wn = self.natural_frequencies.reshape((-1,) + (1,) * t.ndim)
        return t, self.forcing().reshape(wn.shape), wn + self.omega, wn - self.omega

    def modal_velocities(self, t) -> np.ndarray:
        """beta_n'(t), shape (n_modes,) + shape(t) (time derivative of modal_amplitudes)."""
        t, f, s, d = self._modal_terms(t)
        w, wn = self.omega, 0.5 * (s + d)
        # d/dt (cos wt - cos wn t) = wn sin(wn t) - w sin(w t)
        #   = (wn - w) sin(wn t) + w (sin(wn t) - sin(w t))
        #   = d sin(wn t) + 2 w cos(s t/2) sin(d t/2); divide by d*s:
        return f / s * (np.sin(wn * t) + w * t * np.cos(0.5 * s * t) * np.sinc(d * t / (2.0 * math.pi)))

    def steady_amplitudes(self) -> np.ndarray:
        """Particular (steady) amplitudes F_n / (omega_n^2 - omega^2), shape (n_modes,).

        beta_n^steady(t) = steady_n cos(omega t) (Faltinsen & Timokha 2009, ch. 5).
        Unforced (even) modes give 0; a forced mode exactly at resonance gives +/-inf.
        """
        f = self.forcing()
        den = self.natural_frequencies**2 - self.omega**2
        out = np.zeros_like(f)
        forced = f != 0.0
        with np.errstate(divide="ignore"):
            out[forced] = f[forced] / den[forced]
        return out

    def elevation(self, x, t) -> np.ndarray:
        """Surface elevation eta(x, t) above the still level at tank-frame x.

        eta = sum_n beta_n(t) cos(k_n x) (Faltinsen & Timokha 2009, ch. 5).
        ``x`` and ``t`` broadcast together; the result has their broadcast shape.
        """
        x, t = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(t, dtype=float))
        beta = self.modal_amplitudes(t)
        k = self.wavenumbers.reshape((-1,) + (1,) * x.ndim)
        return np.sum(beta * np.cos(k * x), axis=0)

    def pressure(self, x, z, t, rho=1000.0) -> np.ndarray:
        """Linear pressure (gauge) at tank-frame (x, z), z from the bottom, 0 <= z <= depth.

        p = rho g (h - z) + rho sum_n (g beta_n + a X_n) cos(k_n x) cosh(k_n z)/cosh(k_n h)
            - rho a (x - L/2)
        from the linearised Bernoulli equation in the tank frame with
        R_n' = -(g beta_n + a X_n) (Faltinsen & Timokha 2009, ch. 5).  At z = h it
        equals rho g eta up to the truncation of the x - L/2 series.
        """
        rho = _check_positive("rho", rho)
        x, z, t = np.broadcast_arrays(
            np.asarray(x, dtype=float), np.asarray(z, dtype=float), np.asarray(t, dtype=float)
        )
        h = float(self.depth)
        if np.any(z < 0.0) or np.any(z > h):
            raise ValueError(f"z must lie in [0, depth={h}] (linear theory below the still level)")
        beta = self.modal_amplitudes(t)
        shape = (-1,) + (1,) * x.ndim
        k = self.wavenumbers.reshape(shape)
        xn = self.expansion_coefficients.reshape(shape)
        a = self.acceleration(t)
        modal = np.sum((self.g * beta + a * xn) * np.cos(k * x) * _cosh_ratio(k, z, h), axis=0)
        return rho * (self.g * (h - z) + modal - a * (x - 0.5 * float(self.length)))
