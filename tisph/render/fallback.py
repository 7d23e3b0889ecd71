"""The fallback renderer, for machines without Vulkan: Taichi's software GUI (`ti.GUI(show_gui=False)`).

Same inputs and output as `GGUIRenderer.draw`, so the picture layout is the same;
discs are rasterised by the CPU canvas instead of Vulkan.
"""
from __future__ import annotations

import numpy as np
import taichi as ti

from .colormaps import to_uint8


def hex_colours(rgb: np.ndarray) -> np.ndarray:
    """RGB in [0, 1] (N, 3) to 0xRRGGBB integers (ti.GUI's colour format)."""
    b = to_uint8(rgb).astype(np.uint32)
    return (b[..., 0] << 16) | (b[..., 1] << 8) | b[..., 2]


class FallbackRenderer:
    """ti.GUI canvases, one per picture size, never shown."""

    name = "fallback"

    def __init__(self):
        self._guis: dict = {}

    def draw(self, size: tuple[int, int], points: np.ndarray, rgb: np.ndarray, radius_px: float,
             background: tuple[float, float, float]) -> np.ndarray:
        """RGB bytes (height, width, 3), row 0 at the top; `points` in [0, 1]^2 with y up."""
        bg = int(hex_colours(np.asarray(background, dtype=np.float64)[None])[0])
        gui = self._guis.get(size)
        if gui is None:
            gui = self._guis[size] = ti.GUI("tisph", res=size, background_color=bg, show_gui=False)
        gui.clear(bg)
        if len(points):
            gui.circles(np.ascontiguousarray(points, dtype=np.float64), radius=radius_px, color=hex_colours(rgb))
        image = gui.get_image()  # (width, height, 4) float, y up
        return to_uint8(np.flipud(image[:, :, :3].transpose(1, 0, 2)))
