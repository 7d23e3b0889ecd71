"""The live window: a GGUI view of a running `Controller`, with widgets for every change.

Left: the tank, particles coloured by speed, vorticity or pressure, walls light grey,
baffle dark grey; below it the wave probe against time (blue) with the linear
reference (grey, wider) while it applies, about a thin dark zero line.  Right: the
model switches (a button cycles each through its choices), sliders for the numbers
(their ranges from the `tisph.config` parameter table), the geometry (rebuilds the
particles), run controls and the figures (particles, particle-steps/s, simulated over
wall time).  Each frame runs as many steps as fit its budget (`stepping_budget`: 1/fps
less the drawing, and at least as long as the drawing), so the window stays interactive on
CPU as on CUDA.  Under DFSPH on CPU the steps run in a thread of their own while `show()`
renders the last frame (software Vulkan: 15-31 ms a frame, on the CPU), so the drawing and the
stepping share the cores instead of taking turns (`tisph.live.pacing`).
"""
from __future__ import annotations

import textwrap
import time
from pathlib import Path

import numpy as np
import taichi as ti

from .. import backend
from ..config import PARAM_BY_KEY, ConfigError
from ..render.quantities import QUANTITIES, auto_limit
from .controller import COLOURS, GEOMETRY, NUMBERS, SCHEME_NUMBERS, SWITCHES, Controller, _key
from .draw import ParticleColours
from .pacing import LEAD_SHOWS, SteppingThread, overlapped_budget, stepping_budget

SIZE = (1280, 784)
PANEL_X = 0.66  # GUI panels start here and reach the right edge (fractions of the window)
PANEL_W = 1.0 - PANEL_X
TANK_AREA = (0.0, 0.30, 0.655, 1.0)  # x0, y0, x1, y1 of the canvas (y up) for the tank
PLOT_AREA = (0.05, 0.04, 0.63, 0.26)
SPH_COLOUR = (0.12, 0.35, 0.75)  # the probe's SPH elevation: blue
LINEAR_COLOUR = (0.62, 0.62, 0.62)  # the linear theory: a wider mid grey
AXIS_COLOUR = (0.25, 0.25, 0.25)  # eta = 0: a thin, darker line
SPH_WIDTH, LINEAR_WIDTH, AXIS_WIDTH = 0.003, 0.005, 0.002  # line widths, fractions of the window height
# (under Xvfb and lavapipe, a line 0.0013 wide (0.99 px) drew no pixel at all)

# ImGui's metrics in GGUI at scale 1 (default 13-px font and style), in pixels, measured on
# the Xvfb screenshots: a panel's height follows from its rows, a line's width from its length.
CHAR_PX = 7  # advance of one character
TITLE_PX, PAD_PX, BORDER_PX, SPACING_PX = 19, 8, 1, 4  # title bar, window padding, border, item spacing
ROW_PX = 19 + SPACING_PX  # a button, slider or checkbox
TEXT_PX = 13 + SPACING_PX  # a line of text
TEXT_CHARS = int((PANEL_W * SIZE[0] - 2 * (BORDER_PX + PAD_PX)) // CHAR_PX)  # characters a panel line holds
RUN_LINES = 6  # text lines under the run buttons: figures (3), plot legend (2), last message (1)


def panel_px(rows: int, lines: int = 0) -> int:
    """Height of a sub-window holding `rows` widgets and then `lines` lines of text, so no scroll bar shows."""
    return TITLE_PX + 2 * PAD_PX + rows * ROW_PX + lines * TEXT_PX - SPACING_PX + 1


# name, widget rows, text lines; stacked from the top of the window
PANELS = (("Models", len(SWITCHES), 0),
          ("Numbers (no recompile)", len(NUMBERS) - min(len(v) for v in SCHEME_NUMBERS.values()), 0),
          ("Geometry (rebuilds the particles)", len(GEOMETRY) + 1, 0), ("Run", 5, RUN_LINES))

# The sliders take their ranges from the parameter table (`tisph.config.PARAMS`).  Where the
# table leaves a bound open (high = None, or an open low such as cfl's 0), the slider needs a
# UI bound: it is set here, once, and clamped to the table's range.  None keeps the table's bound.
SLIDER_KEYS = {**NUMBERS, "dp": GEOMETRY["dp"], "depth": GEOMETRY["depth"]}
UI_BOUNDS = {
    "alpha": (None, 0.5), "nu": (None, 1e-2), "delta": (None, 0.5), "cs": (None, 0.5),
    "cfl": (0.05, None), "coefsound": (5.0, 40.0), "amplitude": (None, None), "period": (0.3, 3.0),
    "dp": (0.004, 0.05), "depth": (0.05, None),
    "density_tolerance": (1e-4, 0.01), "divergence_tolerance": (1e-3, 0.1),
}
PRESSURE = "pressure"


def slider_caps(c: Controller) -> dict[str, float]:
    """Upper bounds known only once a scene runs: the amplitude the grid was sized for, and
    a depth that leaves the tank a tenth of its height above the water."""
    caps = {"depth": 0.9 * c.settings["tank.height"]}
    if c.motion is not None:
        caps["amplitude"] = c.motion.max_amplitude
    return caps


def slider_range(name: str, cap: float | None = None) -> tuple[float, float]:
    """(low, high) of slider `name`: the table's range, narrowed by `UI_BOUNDS` and `cap`.

    Raises ValueError where the result is not a range the table allows (an open or missing
    bound without a UI bound inside it).
    """
    p = PARAM_BY_KEY[SLIDER_KEYS[name]]
    ui_lo, ui_hi = UI_BOUNDS[name]
    lows = [v for v in (p.low, ui_lo) if v is not None]
    highs = [v for v in (p.high, ui_hi, cap) if v is not None]
    if not lows or not highs:
        raise ValueError(f"slider {name}: {p.key} is {p.allowed()}; give UI_BOUNDS a bound inside it")
    lo, hi = max(lows), min(highs)
    for v in (lo, hi):
        p.check(v, f"slider {name}: ")  # an open bound of the table needs a UI bound inside it
    if not lo < hi:
        raise ValueError(f"slider {name}: empty range [{lo:g}, {hi:g}]")
    return lo, hi


STATIC_RANGES = {name: slider_range(name) for name in SLIDER_KEYS if name not in ("amplitude", "depth")}


def fit(text: str, lines: int) -> list[str]:
    """`text` wrapped to the panel's width, at most `lines` lines (the last one cut with '...')."""
    out = textwrap.wrap(text, TEXT_CHARS) or [""]
    if len(out) > lines:
        out = out[:lines]
        out[-1] = out[-1][: TEXT_CHARS - 3] + "..."
    return out


def run_text(st, colour: str, limit: float, probe: str | None, span: float, linear: bool,
             message: str) -> list[str]:
    """The text lines of the Run panel: figures, the plot's legend, the last message."""
    unit = "Pa" if colour == PRESSURE else QUANTITIES[colour].unit
    scale = f"-{limit:.3g} to +{limit:.3g}" if colour == "vorticity" else f"0 to {limit:.3g}"
    lines = [f"t = {st.t:.3f} s, {st.steps} steps, {st.particles} particles",
             f"{st.particle_steps_per_s / 1e6:.2f} M particle-steps/s, sim/wall {st.sim_per_wall:.3f}",
             f"colour {colour}: {scale} {unit}"]
    if probe is not None and span:
        lines += [f"plot: {probe} over the last 5 s, y +/-{span:.3g} m",
                  "blue SPH, wide grey linear theory, thin dark zero" if linear
                  else "blue SPH, thin dark zero (linear theory not shown)"]
    if message:
        lines += fit(message, max(1, RUN_LINES - len(lines)))
    return [line for text in lines for line in fit(text, 1)]


class LiveWindow:
    def __init__(self, controller: Controller, fps: float = 20.0, show_window: bool = True,
                 overlap: bool | None = None):
        """`overlap`: let the steps run in a thread while `show()` renders (`overlapping`; the
        default on CPU, where the solver and GGUI share no device: on CUDA or Vulkan both
        would use the GPU's queue)."""
        self.c = controller
        self.overlap = backend.current()[0] == "cpu" if overlap is None else overlap
        self._overlapped = False  # this frame's steps run beside `show()` (`overlapping`)
        self._stepping = SteppingThread()
        self.calls_s = 0.0  # the last frame's widgets and drawing calls (overlapped)
        self.show_s = 0.0  # the last `show()`
        self.frame_s = 1.0 / fps
        self.window = ti.ui.Window("tisph live", SIZE, vsync=False, show_window=show_window)
        self.canvas = self.window.get_canvas()
        self.gui = self.window.get_gui()
        self.draw_s = 0.0  # the last frame's widgets, drawing and show(): from its steps to the next frame
        self._stepped_at = None
        self.limit = {}  # colour-range limit per quantity, eased between frames
        self._fields = {}
        self._particles = None
        self._skip = False  # a flip that compiles: draw the notice first, compile next frame
        self._screenshot = False
        self._shown_message = ""
        self.plot_span = 0.0
        self.linear_shown = False
        self.geometry = {"baffle": controller.settings["baffle.enabled"], "dp": controller.settings.dp,
                         "depth": controller.settings["fluid.depth"],
                         "dfsph": controller.settings["time.scheme"] == "dfsph"}

    # -- one frame -----------------------------------------------------------
    def frame(self) -> None:
        """The next frame's steps, widgets and drawing calls; `show()` then shows it.  Where
        the steps overlap the drawing (`overlapping`) they ran beside the last `show()`, and
        are joined here first."""
        self.join()
        self._overlapped = self.overlapping()
        if not self._overlapped:
            if self._stepped_at is not None:
                self.draw_s = time.perf_counter() - self._stepped_at
            if not self._skip:
                self.c.advance(stepping_budget(self.frame_s, self.draw_s))
            self._skip = False
            self._stepped_at = time.perf_counter()
        start = time.perf_counter()
        self._widgets()
        self._draw()
        self.calls_s = time.perf_counter() - start

    def overlapping(self) -> bool:
        """Whether the next frame's steps run beside `show()`: on CPU (`overlap`), where a
        launch runs through the sorts (DFSPH on one thread: 1.10-1.27x the pace of taking
        turns at dp 0.02; WCSPH's launches, which end at each sort, 0.88-1.03x)."""
        return self.overlap and self.c.solver.launches_span_sorts()

    def show(self) -> None:
        """Show the frame; overlapped, the next frame's steps run in a thread meanwhile (none
        after a switch that compiles: its notice shows first)."""
        if self._overlapped:
            if not self._skip:
                budget = overlapped_budget(self.frame_s, self.calls_s, self.show_s)
                self._stepping.start(self.c, budget, lead_s=LEAD_SHOWS * self.show_s)
            self._skip = False
            self._stepped_at = None
        start = time.perf_counter()
        self.window.show()
        self.show_s = time.perf_counter() - start
        if self._overlapped:
            self.draw_s = self.calls_s + self.show_s

    def join(self) -> None:
        """Wait for the steps of the last `show()` (overlapped), and raise what they raised."""
        self._stepping.join()

    def run(self, frames: int | None = None, screenshot: Path | None = None) -> None:
        n = 0
        try:
            while self.window.running and (frames is None or n < frames):
                self.frame()
                n += 1
                if screenshot is not None and frames is not None and n == frames:
                    self.save(screenshot)
                self.show()
        finally:
            self.join()

    def save(self, path: Path) -> None:
        """The current frame as PNG (call before `show()`)."""
        path.parent.mkdir(parents=True, exist_ok=True)
        self.window.save_image(str(path))

    # -- widgets ---------------------------------------------------------------
    def _panels(self):
        """(title, x, y, width, height) of the sub-windows, stacked down the right edge."""
        y = 0.0
        for title, rows, lines in PANELS:
            h = panel_px(rows, lines) / SIZE[1]
            yield title, PANEL_X, y, PANEL_W, h
            y += h

    def _slider(self, w, label: str, value: float, lo: float, hi: float) -> float:
        """The slider's value: `value` itself unless the user moved it (GGUI's sliders are f32)."""
        new = w.slider_float(label, value, lo, hi)
        if np.float32(new) == np.float32(value):
            return value
        return float(f"{new:.6g}")  # drop the f32 digits: 0.1, not 0.10000000149

    def _widgets(self) -> None:
        c, gui = self.c, self.gui
        models_box, numbers_box, geometry_box, run_box = self._panels()
        with gui.sub_window(*models_box) as w:
            models = c.models()
            for switch in SWITCHES:
                if w.button(f"{switch}: {models[switch]}"):
                    choices = PARAM_BY_KEY[_key(switch)].choices
                    nxt = choices[(choices.index(models[switch]) + 1) % len(choices)]
                    self._skip = c.set_model(switch, nxt)
        with gui.sub_window(*numbers_box) as w:
            numbers, caps = c.numbers(), slider_caps(c)
            for name in c.scheme_numbers():
                if c.motion is None and name in ("amplitude", "period"):
                    continue
                lo, hi = STATIC_RANGES[name] if name in STATIC_RANGES else slider_range(name, caps[name])
                new = self._slider(w, name, numbers[name], lo, hi)
                if new != numbers[name]:
                    self._apply(lambda: c.set_number(name, new))
        with gui.sub_window(*geometry_box) as w:
            g = self.geometry
            g["baffle"] = w.checkbox("baffle", g["baffle"])
            g["dp"] = self._slider(w, "dp (m)", g["dp"], *STATIC_RANGES["dp"])
            g["depth"] = self._slider(w, "depth (m)", g["depth"], *slider_range("depth", caps["depth"]))
            g["dfsph"] = w.checkbox("dfsph (divergence-free)", g["dfsph"])
            if w.button("rebuild"):
                self._apply(lambda: c.rebuild(baffle=g["baffle"], dp=g["dp"], depth=g["depth"],
                                              scheme="dfsph" if g["dfsph"] else "wcsph"))
        with gui.sub_window(*run_box) as w:
            if w.button("resume" if c.paused else "pause"):
                c.toggle_pause()
            if w.button("single step"):
                c.single_step()
            if w.button("reset"):
                c.reset()
            if w.button(f"colour: {c.colour}"):
                c.colour = COLOURS[(COLOURS.index(c.colour) + 1) % len(COLOURS)]
            if w.button("screenshot"):
                self._screenshot = True
            probe = c.settings.probes[0].name if c.settings.probes else None
            for line in run_text(c.stats(), c.colour, self.limit.get(c.colour, 0.0), probe, self.plot_span,
                                 self.linear_shown, c.message):
                w.text(line)
        if c.message != self._shown_message:
            self._shown_message = c.message
            if len(c.message) > TEXT_CHARS:  # cut in the panel: the whole of it on the terminal
                print(f"tisph live: {c.message}", flush=True)

    def _apply(self, change) -> None:
        try:
            change()
        except ConfigError as e:
            self.c.message = str(e)

    # -- drawing -------------------------------------------------------------
    def _box(self) -> tuple[float, float, float, float]:
        """World box (x0, z0, x1, z1) of the tank and its walls over the whole motion range."""
        s, m, ini = self.c.settings, self.c.motion, self.c.solver.initial
        reach = m.max_amplitude if m is not None else 0.0
        wall = s["boundary.layers"] * s.dp + 0.02
        top = ini.height + (wall if s["tank.lid"] else 0.02)
        return -reach - wall, -wall, ini.length + reach + wall, top

    def _buffer(self, name: str, n: int, dim: int = 2):
        f = self._fields.get(name)
        if f is None or f.shape[0] < n:
            f = ti.Vector.field(dim, ti.f32, 1 << max(10, (n - 1).bit_length()))
            self._fields[name] = f
        return f

    def _upload(self, name: str, data: np.ndarray, fill: float):
        f = self._buffer(name, len(data), data.shape[1])
        full = np.full((f.shape[0], data.shape[1]), fill, np.float32)
        full[: len(data)] = data
        f.from_numpy(full)
        return f

    def _colours(self) -> ParticleColours:
        if self._particles is None or self._particles.solver is not self.c.solver:  # after a rebuild
            self._particles = ParticleColours(self.c.solver)
        return self._particles

    def _draw(self) -> None:
        ti.set_logging_level(ti.ERROR)  # GGUI's staging kernels warn about f64 -> f32 under f64 defaults
        try:
            self._draw_all()
        finally:
            ti.set_logging_level(ti.WARN)

    def _draw_all(self) -> None:
        c, canvas = self.c, self.canvas
        canvas.set_background_color((1.0, 1.0, 1.0))
        q = c.colour
        particles = self._colours()
        values = particles.fluid_values(q)
        limit = auto_limit(values) if len(values) else 1.0
        self.limit[q] = limit if q not in self.limit else max(limit, 0.9 * self.limit[q] + 0.1 * limit)
        lo, hi = (-self.limit[q], self.limit[q]) if q == "vorticity" else (0.0, self.limit[q])
        scale = particles.fill(q, lo, hi, self._box(), TANK_AREA, SIZE)
        canvas.circles(particles.pos, radius=0.6 * c.settings.dp * scale / SIZE[1], per_vertex_color=particles.col)
        self._plot(canvas)
        if self._screenshot:
            self._screenshot = False
            path = Path(f"tisph_live_{c.solver.steps:07d}.png")
            self.save(path)
            c.message = f"saved {path}"

    def _plot(self, canvas) -> None:
        """The wave probe (blue) and the linear reference (wide grey) over the last few seconds, about zero."""
        c = self.c
        if len(c.series_t) < 2:
            return
        t = np.asarray(c.series_t)
        eta = np.asarray(c.series_eta)
        series = [(eta, SPH_COLOUR, SPH_WIDTH)]
        ref = c.reference(t)
        self.linear_shown = ref is not None
        if ref is not None:
            series.insert(0, (np.asarray(ref), LINEAR_COLOUR, LINEAR_WIDTH))  # under the SPH line
        x0, y0, x1, y1 = PLOT_AREA
        t_lo = max(t[0], t[-1] - 5.0)
        keep = t >= t_lo
        span = self.plot_span = max(1e-3, np.nanmax([np.nanmax(np.abs(s[keep])) for s, _, _ in series]))
        axis = np.array([[x0, (y0 + y1) / 2], [x1, (y0 + y1) / 2]], np.float32)
        canvas.lines(self._upload("axis", axis, 0.0), AXIS_WIDTH, color=AXIS_COLOUR)
        for k, (values, colour, width) in enumerate(series):
            px = x0 + (t[keep] - t_lo) / max(1e-9, t[-1] - t_lo) * (x1 - x0)
            py = (y0 + y1) / 2 + np.nan_to_num(values[keep]) / span * (y1 - y0) / 2
            pts = np.column_stack([px, py]).astype(np.float32)
            segments = np.repeat(pts, 2, axis=0)[1:-1]  # (p0 p1)(p1 p2)...
            canvas.lines(self._upload(f"plot{k}", segments, -10.0), width, color=colour)
