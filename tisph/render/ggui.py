"""The GGUI renderer: particles as discs in an offscreen Vulkan window (`ti.ui.Window(show_window=False)`).

Works after `tisph.backend.init` on any arch; on a machine without a GPU, Mesa's
software Vulkan (lavapipe, Debian's `mesa-vulkan-drivers`) draws it.  Whether
Vulkan works here is decided by `tisph.render.detect` before this is used: a
missing Vulkan can take the whole process down inside Taichi, so it is never
tried in-process first.
"""
from __future__ import annotations

import atexit
import os
import tempfile

import numpy as np
import taichi as ti
from taichi.lang import impl

from .colormaps import to_uint8


class _Window:
    """The process's one hidden GGUI window (of the last picture size) and the fields it draws from.

    Traps measured with Taichi 1.7.4, each a segfault: a window left over from before
    a `ti.reset()` (a change of arch or precision) when the next window opens; two
    windows open at once, at exit; a window not destroyed before the interpreter
    exits, after a reset.  So there is one window at a time, destroyed when the size
    or the Taichi program changes, and at exit.  ImGui writes `imgui.ini` into the
    working directory when a window is destroyed; that happens in a scratch
    directory, so no stray file is left behind.
    """

    def __init__(self):
        self.program = None
        self.size = None
        self.window = None
        self.pos = self.col = None
        atexit.register(self.close)

    def get(self, size: tuple[int, int], n: int):
        """(window, positions, colours) for a picture of `size` and at least `n` points."""
        program = id(impl.get_runtime().prog)
        if program != self.program:
            self.close()
            self.program = program
        if size != self.size:
            self._destroy_window()
            self.window, self.size = ti.ui.Window("tisph", size, show_window=False, vsync=False), size
        if self.pos is None or self.pos.shape[0] < n:  # grows in powers of two: few fields, ever
            capacity = 1 << max(10, (n - 1).bit_length())
            self.pos, self.col = ti.Vector.field(2, ti.f32, capacity), ti.Vector.field(3, ti.f32, capacity)
        return self.window, self.pos, self.col

    def close(self) -> None:
        self._destroy_window()
        self.pos = self.col = None

    def _destroy_window(self) -> None:
        if self.window is not None:
            here = os.getcwd()
            with tempfile.TemporaryDirectory() as scratch:
                os.chdir(scratch)
                try:
                    self.window.destroy()
                finally:
                    os.chdir(here)
        self.window = self.size = None


_WINDOW = None
OFF_CANVAS = -10.0  # where unused slots of the point buffer are drawn: outside [0, 1]^2


def _shared_window() -> _Window:
    global _WINDOW
    if _WINDOW is None:
        _WINDOW = _Window()
    return _WINDOW


class GGUIRenderer:
    """Draws (N, 2) canvas points with per-point colours into the hidden window."""

    name = "ggui"

    def draw(self, size: tuple[int, int], points: np.ndarray, rgb: np.ndarray, radius_px: float,
             background: tuple[float, float, float]) -> np.ndarray:
        """RGB bytes (height, width, 3), row 0 at the top; `points` in [0, 1]^2 with y up."""
        n = len(points)
        ti.set_logging_level(ti.ERROR)  # GGUI's own staging kernels warn about f64 -> f32 under f64 defaults
        try:
            window, pos, col = _shared_window().get(size, n)
            canvas = window.get_canvas()
            canvas.set_background_color(tuple(float(c) for c in background))
            cap = pos.shape[0]
            xy = np.full((cap, 2), OFF_CANVAS, dtype=np.float32)
            xy[:n] = points
            rgb_all = np.zeros((cap, 3), dtype=np.float32)
            rgb_all[:n] = rgb
            pos.from_numpy(xy)
            col.from_numpy(rgb_all)
            canvas.circles(pos, radius=radius_px / size[1], per_vertex_color=col)  # radius: fraction of height
            image = window.get_image_buffer_as_numpy()  # (width, height, 4), y up
        finally:
            ti.set_logging_level(ti.WARN)
        return to_uint8(np.flipud(image[:, :, :3].transpose(1, 0, 2)))
