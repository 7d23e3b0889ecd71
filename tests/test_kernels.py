"""Kernel properties on a regular lattice, for every kernel (cf. SPlisHSPlasH KernelTests)."""
import numpy as np
import pytest

from tisph.models import Kernel, kernels

DP = 0.01
H = 0.91924 * np.sqrt(2.0) * DP


def lattice(offset=(0.0, 0.0)):
    n = 6
    i = np.arange(-n, n + 1)
    gx, gz = np.meshgrid(i, i)
    pts = np.column_stack([gx.ravel(), gz.ravel()]) * DP + np.asarray(offset) * DP
    return pts


@pytest.mark.parametrize("name", [k.value for k in Kernel])
@pytest.mark.parametrize("offset", [(0.0, 0.0), (0.3, 0.1), (0.5, 0.5)])
def test_partition_of_unity(name, offset):
    r = np.linalg.norm(lattice(offset), axis=1)
    w, _ = kernels.evaluate(name, r, H)
    # a lattice sum, not an integral: within 1.5% at h = 1.3 dp (Wendland: 1.0105 on-site)
    assert np.sum(w) * DP * DP == pytest.approx(1.0, abs=1.5e-2)


@pytest.mark.parametrize("name", [k.value for k in Kernel])
def test_zero_gradient_sum_and_linear_consistency_on_lattice(name):
    r_vec = lattice()  # x_a - x_b for a particle at a lattice site
    r = np.linalg.norm(r_vec, axis=1)
    _, f = kernels.evaluate(name, r, H)
    grad = f[:, None] * r_vec
    vol = DP * DP
    scale = np.abs(grad).sum() * vol  # ~1/h
    assert np.abs(np.sum(grad, axis=0) * vol).max() < 1e-12 * scale
    # sum_b (x_b - x_a) (x) grad_a W_ab V_b = I  (first-moment consistency)
    moment = -np.einsum("ni,nj->ij", r_vec, grad) * vol
    assert moment == pytest.approx(np.eye(2), abs=3e-2)  # Wendland 0.974, cubic 1.011 at h = 1.3 dp


@pytest.mark.parametrize("name", [k.value for k in Kernel])
def test_positive_compact_and_decreasing(name):
    r = np.linspace(0.0, 2.5 * H, 501)
    w, f = kernels.evaluate(name, r, H)
    assert np.all(w >= 0.0) and np.all(f <= 0.0)
    assert np.all(w[r >= 2.0 * H] == 0.0)
    assert np.all(np.diff(w) <= 1e-12)
    # F = (dW/dr)/r agrees with a finite difference of W
    mid = (r[1:] + r[:-1]) / 2
    inside = (mid > 0.05 * H) & (mid < 1.95 * H)
    dw = np.diff(w) / np.diff(r)
    _, f_mid = kernels.evaluate(name, mid, H)
    assert np.allclose(dw[inside], (f_mid * mid)[inside], rtol=2e-3, atol=1e-6 * w.max() / H)


def test_normalisation_constants_integrate_to_one():
    """Radial quadrature of W over the plane: 2 pi int_0^2h W r dr = 1."""
    for name in Kernel:
        r = np.linspace(0.0, 2.0 * H, 20001)
        w, _ = kernels.evaluate(name, r, H)
        assert np.trapezoid(2 * np.pi * r * w, r) == pytest.approx(1.0, rel=1e-6)
