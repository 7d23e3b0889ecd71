"""SPH vorticity of the fluid particles (SPEC section 7), in vectorised NumPy.

    omega_a = sum_b V_b  grad_a W_ab x (v_b - v_a),      V_b = m_b / rho_b,

the z-component of the curl in 2-D, with grad_a W_ab = F(r_ab) (x_a - x_b) from
`tisph.models.kernels` and the 2-D cross product  g x u = g_x u_y - g_y u_x.  SPEC section 7
writes the same sum as (v_b - v_a) x grad W_ab with the gradient taken at b
(grad_b W_ab = -grad_a W_ab); with that reading, and in this order, a solid-body
rotation v = Omega (-z, x) gives omega = 2 Omega, as SPEC's check asks (the
difference form makes a uniform flow give exactly 0).

The sum runs over fluid neighbours only: the walls are free-slip in the thesis'
set-up (ViscoBoundFactor = 0), so wall particles' velocities would only add a
spurious shear layer.  Near the free surface and the walls the kernel is cut, and
the plain sum underestimates |omega|; `vorticity` corrects the kernel gradient
(Bonet & Lok 1999) so a linear velocity field gives its exact curl there too.

Neighbours: particles binned in square cells of the kernel support 2h, sorted by
cell; each of the 5 cell offsets of half the 3 x 3 stencil is one vectorised batch
of candidate pairs, so each pair is found once and feeds both of its particles (no
Python loop over particles).
"""
from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from ..models import kernels

DET_MIN = 0.05  # det M below this (1 in the bulk): too few neighbours to invert M


# Neighbour-cell offsets that visit each unordered pair of cells once (the cell itself too).
HALF_STENCIL = ((0, 0), (1, 0), (-1, 1), (0, 1), (1, 1))


def neighbour_pairs(x: np.ndarray, radius: float) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """Batches (a, b, x_a - x_b, |x_a - x_b|) of every unordered pair {a, b} closer than `radius`,
    each pair once.  Particles are sorted by cell first, so the gathers read nearby memory."""
    n = len(x)
    if n == 0:
        return
    cell = np.floor((x - x.min(axis=0)) / radius).astype(np.int64) + 1  # one empty ring of cells
    nx = int(cell[:, 0].max()) + 2
    nz = int(cell[:, 1].max()) + 2
    key = cell[:, 1] * nx + cell[:, 0]
    order = np.argsort(key, kind="stable")
    key, xs = key[order], x[order]
    count = np.bincount(key, minlength=nx * nz)
    start = np.concatenate([[0], np.cumsum(count)[:-1]])
    rows = np.arange(n)
    for dx, dz in HALF_STENCIL:
        nb = key + dz * nx + dx
        cnt = count[nb]
        total = int(cnt.sum())
        if total == 0:
            continue
        a = np.repeat(rows, cnt)
        b = np.repeat(start[nb] - np.cumsum(cnt) + cnt, cnt) + np.arange(total)
        if dx == 0 and dz == 0:
            keep = b > a
            a, b = a[keep], b[keep]
        d = xs[a] - xs[b]
        r = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
        keep = r < radius
        yield order[a[keep]], order[b[keep]], d[keep], r[keep]


def vorticity(x: np.ndarray, v: np.ndarray, rho: np.ndarray, mass: float, h: float,
              kernel: str = "wendland", corrected: bool = True) -> np.ndarray:
    """omega (1/s) at each of the given (fluid) particles; x, v (N, 2) in m, m/s; rho (N,) kg/m^3.

    `mass` is the particle mass (kg per metre of depth, rho0 dx dz), `h` the smoothing
    length (m) and `kernel` a name in `tisph.models.Kernel`.

    One pass accumulates, per particle a (d_ab = x_b - x_a, g_ab = grad_a W_ab),

        S_ij = sum_b V_b g_i (v_b - v_a)_j,     M_ij = sum_b V_b g_i d_j.

    For a linear velocity field S = M (grad v)^T, so the plain SPEC sum is
    omega = S_xy - S_yx (`corrected=False`), which assumes M = I: on a full lattice at
    h = 1.3 dp (Wendland) M = 0.974 I and omega comes out 2.6% low; 38% low in a flat
    free-surface row and 62% in a corner, where the kernel is cut.  `corrected=True` (default)
    uses the kernel-gradient correction of Bonet & Lok (1999): grad v = (M^-1 S)^T,
    omega = (M^-1 S)_xy - (M^-1 S)_yx, exact for any linear field wherever M is
    invertible; where det M < DET_MIN (a splash with a few neighbours) it keeps the
    plain sum.
    """
    x = np.asarray(x, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    n = len(x)
    volume = mass / np.asarray(rho, dtype=np.float64)
    s_sum = np.zeros((n, 2, 2))
    m_sum = np.zeros((n, 2, 2))
    for a, b, d, r in neighbour_pairs(x, 2.0 * h):
        _, f = kernels.evaluate(kernel, r, h)
        g = f[:, None] * d  # grad_a W_ab = F (x_a - x_b); grad_b W_ba = -g
        u = v[b] - v[a]  # v_b - v_a; seen from b it is -u, so b's products equal a's
        at = np.concatenate([a, b])
        vol = np.concatenate([volume[b], volume[a]])
        for i in range(2):
            for j in range(2):
                s_sum[:, i, j] += np.bincount(at, weights=vol * np.tile(g[:, i] * u[:, j], 2), minlength=n)
                if corrected:  # d_ab = x_b - x_a = -(x_a - x_b)
                    m_sum[:, i, j] -= np.bincount(at, weights=vol * np.tile(g[:, i] * d[:, j], 2), minlength=n)
    plain = s_sum[:, 0, 1] - s_sum[:, 1, 0]
    if not corrected:
        return plain
    det = m_sum[:, 0, 0] * m_sum[:, 1, 1] - m_sum[:, 0, 1] * m_sum[:, 1, 0]
    ok = det > DET_MIN
    inv = np.empty_like(m_sum)
    safe = np.where(ok, det, 1.0)
    inv[:, 0, 0], inv[:, 1, 1] = m_sum[:, 1, 1] / safe, m_sum[:, 0, 0] / safe
    inv[:, 0, 1], inv[:, 1, 0] = -m_sum[:, 0, 1] / safe, -m_sum[:, 1, 0] / safe
    grad_t = np.einsum("nik,nkj->nij", inv, s_sum)  # (grad v)^T: [i, j] = d v_j / d x_i
    return np.where(ok, grad_t[:, 0, 1] - grad_t[:, 1, 0], plain)
