"""Smoothing kernels in 2-D: W(r, h) and the gradient factor F with grad W = F r_vec.

Wendland C2 (Wendland 1995; the thesis' "quintic", eq. 2.9):
    W = a (1 - q/2)^4 (2q + 1),  a = 7 / (4 pi h^2),  q = r / h in [0, 2].
Cubic spline (Monaghan & Lattanzio 1985, eq. 2.8):
    W = a (1 - 1.5 q^2 + 0.75 q^3) for q < 1,  a (2 - q)^3 / 4 for 1 <= q < 2,
    a = 10 / (7 pi h^2).
Both have support 2h.
"""
import math

import numpy as np
import taichi as ti

from . import Kernel

ALPHA_H2 = {Kernel.WENDLAND: 7.0 / (4.0 * math.pi), Kernel.CUBIC: 10.0 / (7.0 * math.pi)}  # alpha_D h^2


@ti.func
def normalisation(kernel: ti.template(), h):
    """alpha_D of the kernel in 2-D."""
    return ti.static(ALPHA_H2[kernel]) / (h * h)


@ti.func
def normalisation_from_inv_h(kernel: ti.template(), inv_h):
    """alpha_D from 1/h, without a division (the pair loops' constants)."""
    return ti.static(ALPHA_H2[kernel]) * inv_h * inv_h


@ti.func
def grad_factor_q(kernel: ti.template(), q, a_over_h2):
    """F as a function of q = r/h, given alpha_D / h^2 (hoisted out of the pair loop)."""
    result = 0.0
    if ti.static(kernel == Kernel.WENDLAND):
        e = 1.0 - 0.5 * q
        result = -5.0 * a_over_h2 * e * e * e
    else:
        if q < 1.0:
            result = a_over_h2 * (-3.0 + 2.25 * q)
        else:
            e = 2.0 - q
            result = -0.75 * a_over_h2 * e * e / q
    return result


@ti.func
def w(kernel: ti.template(), r, h):
    """Kernel value W(r) for a distance r <= 2h."""
    q = r / h
    result = 0.0
    a = normalisation(kernel, h)
    if ti.static(kernel == Kernel.WENDLAND):
        e = 1.0 - 0.5 * q
        result = a * e * e * e * e * (2.0 * q + 1.0)
    else:
        if q < 1.0:
            result = a * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
        else:
            e = 2.0 - q
            result = 0.25 * a * e * e * e
    return result


@ti.func
def grad_factor(kernel: ti.template(), r, h):
    """F(r) = (dW/dr) / r, so that grad_a W_ab = F r_ab; F <= 0."""
    return grad_factor_q(kernel, r / h, normalisation(kernel, h) / (h * h))


@ti.kernel
def _evaluate(kernel: ti.template(), r: ti.types.ndarray(), h: ti.f64,
              w_out: ti.types.ndarray(), f_out: ti.types.ndarray()):
    for i in range(r.shape[0]):
        if r[i] < 2.0 * h:
            w_out[i] = w(kernel, r[i], h)
            f_out[i] = grad_factor(kernel, r[i], h)
        else:
            w_out[i] = 0.0
            f_out[i] = 0.0


def evaluate(name: str, r, h: float):
    """W(r) and F(r) at the distances `r` (numpy), for tests and post-processing."""
    r = np.ascontiguousarray(r, dtype=np.float64)
    w_out, f_out = np.empty_like(r), np.empty_like(r)
    _evaluate(Kernel(name), r, h, w_out, f_out)
    return w_out, f_out
