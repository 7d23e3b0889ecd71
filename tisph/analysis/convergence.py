"""Self-convergence of a dp ladder: the error of each run against the finest, and the observed
order of convergence (Roache 1998, "Verification and Validation in Computational Science and
Engineering", ch. 5: the generalised Richardson estimate for a non-constant refinement ratio).

A run's probe series are compared on the finest run's output times (linear interpolation:
the rows of runs of different dp fall a step apart), over a window of simulated time.
"""
from __future__ import annotations

import numpy as np


def difference_rms(t, y, t_ref, y_ref, window: tuple[float, float]) -> float:
    """RMS of y - y_ref over the reference times inside `window`, y interpolated onto them."""
    t, y, t_ref, y_ref = (np.asarray(a, float) for a in (t, y, t_ref, y_ref))
    keep = (t_ref >= window[0]) & (t_ref <= window[1]) & (t_ref >= t[0]) & (t_ref <= t[-1]) & np.isfinite(y_ref)
    d = np.interp(t_ref[keep], t, y) - y_ref[keep]
    return float(np.sqrt(np.mean(d * d))) if d.size else float("nan")


def fitted_order(dps, errors) -> float:
    """The slope of log(error) against log(dp), least squares: e ~ C dp^p (needs two points
    with a positive error)."""
    dps, errors = np.asarray(dps, float), np.asarray(errors, float)
    ok = errors > 0
    if ok.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(dps[ok]), np.log(errors[ok]), 1)[0])


def richardson_order(dps, e12: float, e23: float) -> float:
    """The order p with (dp1^p - dp2^p) / (dp2^p - dp3^p) = e12 / e23, for dp1 > dp2 > dp3
    and e12, e23 the differences of the solutions on (1, 2) and (2, 3): the solution then
    converges as u + C dp^p.  Found by bisection on p in (0.05, 8); NaN where the ratio
    has no such p (oscillatory or no convergence)."""
    d1, d2, d3 = (float(d) for d in dps)
    if not (d1 > d2 > d3 > 0) or not (e12 > 0 and e23 > 0):
        return float("nan")
    target = e12 / e23

    def ratio(p):
        return (d1 ** p - d2 ** p) / (d2 ** p - d3 ** p)

    lo, hi = 0.05, 8.0
    if not (min(ratio(lo), ratio(hi)) <= target <= max(ratio(lo), ratio(hi))):
        return float("nan")
    for _ in range(100):  # ratio(p) increases with p
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ratio(mid) < target else (lo, mid)
    return 0.5 * (lo + hi)


def converged_from(dps, errors, tolerance: float) -> float:
    """The coarsest dp from which every finer run's error is within `tolerance` (NaN if none)."""
    order = np.argsort(dps)[::-1]  # coarse to fine
    dps, errors = np.asarray(dps, float)[order], np.asarray(errors, float)[order]
    for i in range(len(dps)):
        if np.all(errors[i:] <= tolerance):
            return float(dps[i])
    return float("nan")


def is_ordered(dps, errors) -> bool:
    """Whether the error falls as dp falls, run after run."""
    order = np.argsort(dps)[::-1]
    e = np.asarray(errors, float)[order]
    return bool(np.all(np.diff(e) < 0))
