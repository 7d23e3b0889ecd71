"""Colour maps as plain NumPy: values -> RGB in [0, 1], linear between tabulated anchors.

- `SEQUENTIAL` (speed |v|): viridis (van der Walt & Smith, matplotlib 2.0), perceptually
  uniform and readable in grey-scale; lo maps to dark purple, hi to yellow.
- `DIVERGING` (vorticity): ColorBrewer's RdBu reversed (Brewer 2002; matplotlib's
  "RdBu_r"): blue for negative (clockwise), near-white at zero, red for positive
  (counter-clockwise). Use it with a range symmetric about zero (`symmetric_range`).

Both tables are the maps sampled at 17 equally spaced points (matplotlib 3.x, 4 digits);
between anchors the colour is interpolated linearly, so a value at an anchor gets
exactly the tabulated colour. NaN maps to `NAN_COLOUR`.
"""
from __future__ import annotations

import numpy as np

SEQUENTIAL = np.array([
    [0.2670, 0.0049, 0.3294], [0.2823, 0.0950, 0.4173], [0.2788, 0.1755, 0.4834], [0.2590, 0.2515, 0.5247],
    [0.2297, 0.3224, 0.5457], [0.1994, 0.3876, 0.5546], [0.1727, 0.4488, 0.5579], [0.1490, 0.5081, 0.5572],
    [0.1276, 0.5669, 0.5506], [0.1206, 0.6258, 0.5335], [0.1579, 0.6838, 0.5017], [0.2461, 0.7389, 0.4520],
    [0.3692, 0.7889, 0.3829], [0.5160, 0.8312, 0.2943], [0.6785, 0.8637, 0.1895], [0.8456, 0.8873, 0.0997],
    [0.9932, 0.9062, 0.1439]])
DIVERGING = np.array([
    [0.0196, 0.1882, 0.3804], [0.0885, 0.3211, 0.5649], [0.1634, 0.4450, 0.6975], [0.2471, 0.5557, 0.7541],
    [0.4207, 0.6764, 0.8187], [0.6065, 0.7898, 0.8803], [0.7615, 0.8685, 0.9246], [0.8780, 0.9257, 0.9519],
    [0.9691, 0.9665, 0.9649], [0.9839, 0.8976, 0.8468], [0.9825, 0.8007, 0.7061], [0.9603, 0.6678, 0.5363],
    [0.8946, 0.5038, 0.3998], [0.8171, 0.3322, 0.2810], [0.7285, 0.1550, 0.1974], [0.5769, 0.0554, 0.1493],
    [0.4039, 0.0000, 0.1216]])
NAN_COLOUR = np.array([0.5, 0.5, 0.5])
MAPS = {"sequential": SEQUENTIAL, "diverging": DIVERGING}


def colours(table: np.ndarray, values, lo: float, hi: float) -> np.ndarray:
    """RGB (N, 3) in [0, 1] for `values`: s = (v - lo) / (hi - lo), clipped to [0, 1], then
    linear interpolation between the table's anchors at s = k / (len(table) - 1)."""
    if not hi > lo:
        raise ValueError(f"colour range: hi ({hi}) must exceed lo ({lo})")
    v = np.asarray(values, dtype=np.float64)
    s = np.clip((v - lo) / (hi - lo), 0.0, 1.0)
    bad = ~np.isfinite(s)
    s = np.where(bad, 0.0, s) * (len(table) - 1)
    i = np.minimum(s.astype(np.int64), len(table) - 2)
    f = (s - i)[..., None]
    rgb = table[i] * (1.0 - f) + table[i + 1] * f
    rgb[bad] = NAN_COLOUR
    return rgb


def symmetric_range(limit: float) -> tuple[float, float]:
    """(-limit, +limit): the diverging map's centre colour then sits at exactly zero."""
    return -abs(limit), abs(limit)


def to_uint8(rgb: np.ndarray) -> np.ndarray:
    """RGB in [0, 1] to bytes, rounding to nearest."""
    return np.clip(np.rint(np.asarray(rgb) * 255.0), 0, 255).astype(np.uint8)
