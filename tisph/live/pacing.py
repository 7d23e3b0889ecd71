"""A live frame's wall time: the steps and the drawing take turns, or (on CPU) overlap.

Taking turns, a frame steps for what 1/fps leaves after the last frame's drawing
(`stepping_budget`).  On CPU, software Vulkan renders a frame in 15-27 ms (lavapipe, 2
cores), a third of a frame at 20 frames/s; there the next frame's steps run in a thread while
GGUI's `show()` renders (`overlapped_budget`, `SteppingThread`).  `show()` holds Python's lock
(a Python thread spinning beside it ran at a fifth of its pace, and slowed the frames from 19
to 29 ms), so only a launch already under way runs meanwhile: the thread's first launch goes
on for LEAD_SHOWS times the last `show()` (`Controller.advance`'s `lead_s`).  The window's
thread touches the solver only between `join` and the next `start`.  Where a launch ends at
every neighbour sort (WCSPH), the window takes turns (`LiveWindow.overlapping`).
"""
from __future__ import annotations

import threading

MIN_STEPPING_S = 0.002  # a frame steps at least this long
SLOW_DRAW_FRAMES = 4  # and, after a slow drawing, at most this many frame times
# Overlapped, the first launch runs for this many times the last show() at the pace of a
# run (DFSPH, dp 0.02, the pace over taking turns, one run each: 1.10x at 1, 1.18x at 1.5,
# 1.27x at 2, 2026-12-22): beside show() the stepping slows, and a launch that ends first
# waits for Python's lock until show() returns.
LEAD_SHOWS = 2.0


def stepping_budget(frame_s: float, draw_s: float) -> float:
    """A frame's wall seconds of stepping: what the frame time leaves after the last frame's
    drawing (widgets, drawing and `show()`), and no less than that drawing, so that where the
    drawing is slow (software Vulkan: ~45 ms a `show()`) half the wall time still steps; but
    no more than SLOW_DRAW_FRAMES frame times, so that a frame that rebuilt the particles
    (seconds) is not followed by seconds of stepping without a frame."""
    return max(frame_s - draw_s, min(draw_s, SLOW_DRAW_FRAMES * frame_s), MIN_STEPPING_S)


def overlapped_budget(frame_s: float, calls_s: float, show_s: float) -> float:
    """A frame's wall seconds of stepping while `show()` renders: what the frame time leaves
    after the widgets and drawing calls, and no less than the last `show()`, so that the steps
    last as long as the drawing; but no more than SLOW_DRAW_FRAMES frame times (after a
    rebuild) and no less than MIN_STEPPING_S."""
    return max(frame_s - calls_s, min(show_s, SLOW_DRAW_FRAMES * frame_s), MIN_STEPPING_S)


class SteppingThread:
    """A controller's `advance` in a thread: `start` it, `join` it; `join` raises what it raised."""

    def __init__(self):
        self._thread: threading.Thread | None = None
        self._failure: BaseException | None = None

    def start(self, controller, budget_s: float, lead_s: float) -> None:
        self.join()
        self._thread = threading.Thread(target=self._run, args=(controller, budget_s, lead_s), daemon=True)
        self._thread.start()

    def _run(self, controller, budget_s: float, lead_s: float) -> None:
        try:
            controller.advance(budget_s, lead_s=lead_s)
        except BaseException as e:  # raised again by `join`, in the caller's thread
            self._failure = e

    def join(self) -> None:
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        failure, self._failure = self._failure, None
        if failure is not None:
            raise failure
